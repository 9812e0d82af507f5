"""A campaign killed with SIGKILL in the middle of a run resumes: only the missing runs are computed, and
no finished run is lost or computed again (same files, same inodes and mtimes, one "done" in the log).
Then the analysis settings change: the runs are analysed again and their recordings are kept."""
import json
import os
import signal
import subprocess
import time

import pytest

from campaign_support import PYTHON, compacta_cli, environment, tiny_table
from compacta import campaign

pytestmark = pytest.mark.slow   # two compactions in subprocesses, one killed: about 15 s

M_VALUES = (1, 16)


def _done_files(out):
    """{run name: [(inode, mtime) of its analysis, of its recording]} for the finished runs."""
    files = {}
    for run in campaign.status(out)["runs"]:
        if run["state"] == "done":
            files[run["name"]] = [(p.stat().st_ino, p.stat().st_mtime_ns)
                                  for p in (out / "runs" / f"{run['name']}.json", out / "runs" / f"{run['name']}.h5")]
    return files


def test_sigkill_mid_run_then_resume(tmp_path):
    table = tmp_path / "tiny.toml"
    table.write_text(tiny_table(M_VALUES, name="resume"))
    out = tmp_path / "out"
    env = environment(tmp_path)
    client = subprocess.Popen([PYTHON, "-m", "compacta", "campaign", "run", str(table), "--out", str(out),
                               "--workers", "1", "--no-report"], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.time() + 240
        while True:           # wait for the first finished run, then kill the client and its worker
            assert client.poll() is None, f"the campaign ended before it was killed: {client.stderr.read()[-2000:]}"
            assert time.time() < deadline, "no run finished in time"
            if (out / "plan.json").exists() and campaign.status(out)["counts"]["done"] >= 1:
                break
            time.sleep(0.1)
        os.killpg(client.pid, signal.SIGKILL)
        client.wait(timeout=30)
    finally:
        if client.poll() is None:
            os.killpg(client.pid, signal.SIGKILL)
            client.wait(timeout=30)
    status = campaign.status(out)
    finished = _done_files(out)
    assert 1 <= status["counts"]["done"] < len(M_VALUES)
    assert status["counts"]["running"] == 0 and status["client"] is None   # the dead client runs nothing
    missing = {r["name"] for r in status["runs"] if r["state"] != "done"}
    first_events = len((out / "log.jsonl").read_text().splitlines())

    result = compacta_cli(["campaign", "run", str(table), "--out", str(out), "--workers", "1", "--no-report"], env)
    assert result.returncode == 0, result.stderr
    assert f"{len(finished)} finished or failed (skipped), {len(missing)} to run" in result.stdout

    status = campaign.status(out)
    assert status["counts"]["done"] == len(M_VALUES)
    after = _done_files(out)
    for name, stats in finished.items():
        assert after[name] == stats, f"finished run {name} was rewritten"
    events = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    resumed = events[first_events:]
    assert {e["run"] for e in resumed if e["event"] == "submitted"} == missing
    done_counts = {}
    for e in events:
        if e["event"] == "done":
            done_counts[e["run"]] = done_counts.get(e["run"], 0) + 1
    assert done_counts == {r["name"]: 1 for r in status["runs"]}
    assert not list((out / "runs").glob(".tmp-*"))             # the killed run's partial recording is gone

    # New analysis settings: same compactions, so the recordings stay and only the analyses are redone.
    table.write_text(tiny_table(M_VALUES, name="resume").replace("auto_states = 1", "auto_states = 1\nbins = 12"))
    result = compacta_cli(["campaign", "run", str(table), "--out", str(out), "--workers", "2", "--no-report"], env)
    assert result.returncode == 0, result.stderr
    assert f"{len(M_VALUES)} of them only analysed" in result.stdout
    reanalysed = _done_files(out)
    assert set(reanalysed) == set(after)
    for name in after:
        assert reanalysed[name][1] == after[name][1], f"the recording of {name} was rewritten"
        assert reanalysed[name][0] != after[name][0]
        analysis = json.loads((out / "runs" / f"{name}.json").read_text())
        assert analysis["settings"]["bins"] == 12 and analysis["campaign"]["analysis_only"]
        assert analysis["campaign"]["compaction"]["steps"] > 0        # the compaction's record carried over
