"""A tiny campaign (3 m values and one run that cannot converge) on the local pool and on a real dask
cluster: a scheduler and two single-threaded workers started as separate processes on loopback. The runs
are deterministic, so both summaries must be equal; the failing run is failed in status and summary and
does not stop the others."""
import json
import os
import signal
import subprocess
import time

import pytest

from campaign_support import PYTHON, assert_close_tree, comparable, compacta_cli, environment, tiny_table
from compacta import campaign, cli
from compacta.campaign.store import CampaignDirectory
from compacta.campaign.summary import summarize

pytestmark = pytest.mark.slow   # four compactions twice, locally and on a dask cluster: about 28 s

M_VALUES = (1, 3, 9)
FAILING_M = 2


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    path = root / "tiny.toml"
    path.write_text(tiny_table(M_VALUES, failing_m=FAILING_M))
    return root, path


@pytest.fixture(scope="module")
def local_campaign(tables):
    root, path = tables
    out = root / "local"
    os.environ.setdefault("COMPACTA_CACHE", str(root / "beds"))
    counts = campaign.run(path, out, workers=2)
    return out, counts


def _stop(processes):
    for process in processes:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGTERM)
    for process in processes:
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)


@pytest.fixture(scope="module")
def dask_cluster(tables):
    """tcp://127.0.0.1:PORT of a scheduler with two --nthreads 1 workers, all killed at the end."""
    root, _ = tables
    env = environment(root)
    scheduler_file = root / "scheduler.json"
    processes = []
    try:
        processes.append(subprocess.Popen(
            [PYTHON, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
             "--dashboard-address", ":0", "--scheduler-file", str(scheduler_file)],
            env=env, stdout=subprocess.DEVNULL, stderr=open(root / "scheduler.log", "w"), start_new_session=True))
        deadline = time.time() + 60
        address = None
        while address is None:          # the scheduler creates the file, then writes it
            if time.time() > deadline or processes[0].poll() is not None:
                pytest.fail(f"the dask scheduler did not start: {(root / 'scheduler.log').read_text()[-2000:]}")
            time.sleep(0.1)
            try:
                address = json.loads(scheduler_file.read_text())["address"]
            except (OSError, ValueError, KeyError):
                pass
        for k in range(2):
            processes.append(subprocess.Popen(
                [PYTHON, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--no-nanny",
                 "--dashboard-address", ":0", "--local-directory", str(root / f"worker{k}")],
                env=env, stdout=subprocess.DEVNULL, stderr=open(root / f"worker{k}.log", "w"),
                start_new_session=True))
        from distributed import Client
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        _stop(processes)


def test_failed_run_is_recorded_and_the_others_complete(local_campaign):
    out, counts = local_campaign
    assert counts == {"done": 3, "failed": 1, "computed": 4}
    info = campaign.status(out)
    assert info["counts"] == {"done": 3, "running": 0, "failed": 1, "pending": 0}
    failed = [r for r in info["runs"] if r["state"] == "failed"]
    assert [r["m"] for r in failed] == [FAILING_M]
    assert failed[0]["error"].startswith("ConvergenceError")
    summary = json.loads((out / "summary.json").read_text())
    rows = {r["m"]: r for r in summary["runs"]}
    assert rows[FAILING_M]["state"] == "failed" and rows[FAILING_M]["error"]["type"] == "ConvergenceError"
    for m in M_VALUES:
        assert rows[m]["state"] == "done" and rows[m]["final_rho"] == pytest.approx(0.70, abs=2e-3)
        assert rows[m]["beta"]["value"] > 0 and rows[m]["K"]["value"] > 0
        onset = rows[m]["onset"]    # the analysis's bracket of the jamming point, carried into the table
        assert onset["last_unjammed_rho"] < onset["first_loaded_rho"] <= rows[m]["final_rho"]
        assert f"{onset['last_unjammed_rho']:.4f}–{onset['first_loaded_rho']:.4f}" in (out / "summary.md").read_text()
        heckel, kawakita = rows[m]["heckel"], rows[m]["kawakita"]  # the compaction equations, per run
        assert heckel["P_y"]["value"] > 0 and 0 < heckel["r_squared"] <= 1
        assert 0 < kawakita["a"]["value"] < 1 and kawakita["P_K"]["value"] > 0
        cooper_eaton = rows[m]["cooper_eaton"]                  # a fit, or the reason the curve allows none
        assert "error" in cooper_eaton or (cooper_eaton["k_1"]["value"] < cooper_eaton["k_2"]["value"]
                                           and 0 < cooper_eaton["r_squared"] <= 1)
    assert "| Heckel P_y [Pa] |" in (out / "summary.md").read_text()
    assert "| Cooper–Eaton a_1 |" in (out / "summary.md").read_text()
    beta_fit = summary["fits"]["tiny"]["beta"]
    assert "beta_inf" in beta_fit or "error" in beta_fit        # three m values: a fit, unless an interval is open
    assert (out / "figures" / "vs_m.png").stat().st_size > 10_000
    cells = summary["laguerre"]                                 # the local law's check per analysed state
    assert sorted(run["m"] for run in cells.values()) == sorted(M_VALUES)
    for run in cells.values():
        assert run["states"] and all(0 <= s["violating_fraction"] <= 1 for s in run["states"])
    assert (out / "figures" / "local_law.png").stat().st_size > 10_000
    assert (out / "figures" / "equations_vs_m.png").stat().st_size > 10_000
    curves = {c["m"]: c for c in summary["curves"]["tiny"]}     # each done run's loading branch
    assert sorted(curves) == sorted(M_VALUES)
    for m, curve in curves.items():
        assert len(curve["rho"]) == len(curve["sigma"]) == len(curve["Z"]) == rows[m]["steps"]  # a record per step
        assert curve["rho"][-1] == pytest.approx(rows[m]["final_rho"])
        assert curve["rho_c"] == rows[m]["rho_c"]["value"] and curve["structure"]
    assert summary["spread"] == []                              # one seed per m: no spread to give
    for name in ("curves", "compaction_equations", "crystalline", "distributions_vs_m"):
        assert (out / "figures" / f"{name}_tiny.png").stat().st_size > 10_000
    assert f"| tiny | {FAILING_M:g} | 1 | failed: ConvergenceError |" in (out / "summary.md").read_text()


def test_status_cli_shows_the_failed_run(local_campaign, capsys):
    out, _ = local_campaign
    assert cli.main(["campaign", "status", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "3 done, 0 running, 1 failed, 0 pending of 4" in printed
    assert "ConvergenceError" in printed


def test_dask_cluster_gives_the_local_summary(local_campaign, tables, dask_cluster):
    root, path = tables
    out = root / "dask"
    result = compacta_cli(["campaign", "run", str(path), "--out", str(out), "--scheduler", dask_cluster,
                           "--no-report"], environment(root))
    assert result.returncode == 1, result.stderr          # 1: a run failed (the ConvergenceError one)
    assert "dask cluster of 2 worker(s)" in result.stdout
    local = json.loads((local_campaign[0] / "summary.json").read_text())
    remote = json.loads(json.dumps(summarize(CampaignDirectory(out))))     # as summary.json holds it
    assert comparable(remote) == comparable(local)
    assert_close_tree(remote.get("structure"), local.get("structure"))
    pids = {json.loads((out / "runs" / f"{r['name']}.json").read_text())["campaign"]["pid"]
            for r in campaign.status(out)["runs"] if r["state"] == "done"}
    assert len(pids) == 2 and os.getpid() not in pids      # computed on both workers, not in the client
