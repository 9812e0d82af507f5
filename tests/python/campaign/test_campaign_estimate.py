"""The campaign's cost estimate has every part of what a campaign spends: the compactions, their analyses,
and the client's and the workers' start-up, each counted once per run or per process. (How close it comes to
the CPU a campaign takes is a measurement, bench/campaign_estimate.py, since CPU seconds depend on the load.)"""
import pytest

from campaign_support import tiny_table
from compacta.campaign import cost, table


def test_the_estimate_adds_the_analyses_and_the_start_up_to_the_compactions(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(tiny_table((1, 5)))
    runs = table.load(path).runs
    one, two = cost.estimate(runs, workers=1), cost.estimate(runs, workers=2)
    tables = sum(cost.run_seconds(s) for s in runs)  # the measured compactions' table, scaled to these runs
    compactions = tables + sum(cost.STEP_SECONDS * cost.steps(s) for s in runs)  # and the fixed cost per step
    analyses = sum(cost.analysis_seconds(s) for s in runs)
    assert one["compaction_seconds"] == pytest.approx(compactions) and compactions > 0
    assert one["analysis_seconds"] == pytest.approx(analyses) and analyses > 0
    assert one["overhead_seconds"] == pytest.approx(cost.CLIENT_SECONDS + cost.WORKER_START_SECONDS)
    assert two["overhead_seconds"] == pytest.approx(cost.CLIENT_SECONDS + 2 * cost.WORKER_START_SECONDS)
    assert one["cpu_seconds"] == pytest.approx(compactions + analyses + one["overhead_seconds"])
    # On a tiny bed the per-step cost, the start-up and the analyses are most of it, which the compactions'
    # table alone would miss.
    assert one["cpu_seconds"] > 3 * tables
    # Two workers share the runs: the wall time falls, the CPU does not.
    assert two["wall_seconds"] < one["wall_seconds"] and two["cpu_seconds"] > one["cpu_seconds"]


def test_a_run_that_is_only_analysed_is_charged_its_analysis(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(tiny_table((1, 5)))
    first, second = table.load(path).runs
    both = cost.estimate([first], workers=1, analysed=[second])
    alone = cost.estimate([first], workers=1)
    assert both["runs"] == 2 and both["analysis_only"] == 1
    assert both["compaction_seconds"] == pytest.approx(alone["compaction_seconds"])
    assert both["analysis_seconds"] == pytest.approx(alone["analysis_seconds"] + cost.analysis_seconds(second))
    assert "2 run(s) (1 only analysed)" in cost.describe(both)


def test_the_default_path_on_a_bed_where_it_was_measured_is_charged_the_measured_mean():
    spec = table.RunSpec(bed={"name": "20k", "n": cost.PRESET_N["20k"], "seed": 1},
                         law={"m": 4.0}, compaction=dict(cost.DEFAULT_PATH, rho_max=0.95), analysis={})
    measured = sum(cost.SCHEDULE_MEASURED["20k"]) / len(cost.SCHEDULE_MEASURED["20k"])
    assert cost.run_seconds(spec) == pytest.approx(measured)
    assert not cost.schedule_unmeasured(spec)
    assert "1 run(s) take the default path on a bed where it was measured" in cost.describe(cost.estimate([spec], 1))
    # to a lower density it is charged less, as every run is
    lower = table.RunSpec(bed=spec.bed, law=spec.law, compaction=dict(spec.compaction, rho_max=0.8), analysis={})
    assert 0.5 * measured < cost.run_seconds(lower) < measured
    # another path, or another bed, is the model's: an extrapolation from the 6k bed, called a lower bound
    for bed, compaction in ((spec.bed, dict(spec.compaction, jamming_increment=5e-4)),
                            ({"name": "big", "n": cost.PRESET_N["20k"], "seed": 1}, spec.compaction)):
        other = table.RunSpec(bed=bed, law=spec.law, compaction=compaction, analysis={})
        assert cost.schedule_unmeasured(other) and cost.run_seconds(other) != pytest.approx(measured)
