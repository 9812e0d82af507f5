"""The campaign's cost estimate against what a small table costs: compactions, analyses, worker start-up and
the report, measured with getrusage over this process and its worker processes."""
import os
import resource

import pytest

from campaign_support import tiny_table
from compacta import campaign
from compacta.campaign import cost, table

# Two compactions and their analyses (about 17 s), and a CPU-time measurement that other processes on the
# cores inflate: it runs with the slow tests, which ctest runs alone (CMakeLists.txt: RUN_SERIAL).
pytestmark = pytest.mark.slow


def cpu_seconds() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def test_estimate_meets_the_measured_cpu_of_a_small_table(tmp_path, monkeypatch):
    monkeypatch.setenv("COMPACTA_CACHE", str(tmp_path / "beds"))
    path = tmp_path / "small.toml"
    path.write_text(tiny_table((1, 5)))
    estimated = cost.estimate(table.load(path).runs, workers=1)
    assert estimated["analysis_seconds"] > 0 and estimated["overhead_seconds"] > 0
    start = cpu_seconds()
    counts = campaign.run(path, tmp_path / "out", workers=1, echo=open(os.devnull, "w"))
    measured = cpu_seconds() - start
    assert counts["done"] == 2
    # The estimate leaves nothing out: the whole campaign's CPU is within a factor 2 of it either way (5.9 s
    # against 6.8 s when written). The compactions' table alone said 0.6 s, a tenth of it.
    print(f"campaign CPU {measured:.2f} s, estimated {estimated['cpu_seconds']:.2f} s")
    assert 0.5 < measured / estimated["cpu_seconds"] < 2.0, (measured, estimated)
    compactions_only = sum(cost.run_seconds(s) for s in table.load(path).runs)
    assert measured / compactions_only > 3
