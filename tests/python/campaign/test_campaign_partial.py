"""A campaign whose client and worker are killed in the middle of a compaction resumes that compaction from its
last complete record (runs/NAME.partial.h5) instead of starting it again, and its recording equals the one an
uninterrupted campaign writes, bit for bit. A partial recording that already reached rho_max is analysed as it is;
one that cannot be resumed is compacted again."""
import json
import os
import signal
import subprocess
import shutil
import time

import pytest

from campaign_support import PYTHON, compacta_cli, environment, tiny_table
from run_support import comparable_records
import compacta
from compacta import campaign

pytestmark = pytest.mark.slow   # a campaign run three times, once killed: about 18 s

# One run, long enough (the default schedule's fine steps to rho = 0.80, a few hundred records) to be killed in.
TABLE = tiny_table((1,), rho_max=0.80, name="partial")


def _worker_recording(runs):
    """The records of the worker's temporary recording so far (0 while there is none)."""
    for path in runs.glob(".tmp-*.h5"):
        try:
            with compacta.open(path) as rec:
                return len(rec)
        except compacta.RecordingError:
            return 0
    return 0


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The table, the subprocess environment, and the uninterrupted campaign's run name and records."""
    folder = tmp_path_factory.mktemp("partial")
    table = folder / "partial.toml"
    table.write_text(TABLE)
    env = environment(folder)
    out = folder / "reference"
    result = compacta_cli(["campaign", "run", str(table), "--out", str(out), "--workers", "1", "--no-report"],
                          env, timeout=600)
    assert result.returncode == 0, result.stderr
    (name,) = [r["name"] for r in campaign.status(out)["runs"]]
    return table, env, out, name, comparable_records(out / "runs" / f"{name}.h5")


def test_killed_compaction_resumes_from_its_last_record(reference, tmp_path):
    table, env, _, name, full = reference

    out = tmp_path / "out"
    client = subprocess.Popen([PYTHON, "-m", "compacta", "campaign", "run", str(table), "--out", str(out),
                               "--workers", "1", "--no-report"], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.time() + 300
        while _worker_recording(out / "runs") < len(full) // 4:  # a quarter of the records are on disk
            assert client.poll() is None, f"the campaign ended before it was killed: {client.stderr.read()[-2000:]}"
            assert time.time() < deadline, "the compaction did not get going in time"
            time.sleep(0.02)
    finally:
        os.killpg(client.pid, signal.SIGKILL)
        client.wait(timeout=30)

    result = compacta_cli(["campaign", "run", str(table), "--out", str(out), "--workers", "1", "--no-report"],
                          env, timeout=600)
    assert result.returncode == 0, result.stderr
    assert comparable_records(out / "runs" / f"{name}.h5") == full
    assert not (out / "runs" / f"{name}.partial.h5").exists() and not list((out / "runs").glob(".tmp-*"))
    submitted = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    submitted = [e for e in submitted if e["event"] == "submitted"]
    assert [e["partial"] for e in submitted] == [False, True]
    record = json.loads((out / "runs" / f"{name}.compaction.json").read_text())["compaction"]
    assert len(full) // 4 <= record["resumed_at_step"] < len(full)
    assert record["steps"] == len(full)


def _as_partial(finished, out, name):
    """The finished campaign copied to `out` with its run's recording left as a partial and its results gone,
    as a client killed during the analysis leaves it."""
    shutil.copytree(finished, out)
    for suffix in (".json", ".compaction.json", ".curve.txt"):
        (out / "runs" / f"{name}{suffix}").unlink()
    (out / "runs" / f"{name}.h5").rename(out / "runs" / f"{name}.partial.h5")


def test_a_complete_partial_is_analysed_not_compacted_again(reference, tmp_path):
    """A partial recording already at rho_max (its client killed during the analysis, before the rename) is
    complete: the run takes it as its recording, runs no step, and analyses it."""
    table, env, finished, name, full = reference
    out = tmp_path / "out"
    _as_partial(finished, out, name)
    result = compacta_cli(["campaign", "run", str(table), "--out", str(out), "--workers", "1", "--no-report"],
                          env, timeout=600)
    assert result.returncode == 0, result.stderr
    record = json.loads((out / "runs" / f"{name}.compaction.json").read_text())["compaction"]
    assert "partial_refused" not in record
    assert record["resumed_at_step"] == record["steps"] == len(full)
    assert comparable_records(out / "runs" / f"{name}.h5") == full
    assert (out / "runs" / f"{name}.json").exists()
    assert not (out / "runs" / f"{name}.partial.h5").exists()


def test_a_partial_that_cannot_be_resumed_is_compacted_again(reference, tmp_path):
    """A damaged partial recording is refused by resume; the run then compacts from the start and says why."""
    table, env, finished, name, full = reference
    out = tmp_path / "out"
    _as_partial(finished, out, name)
    (out / "runs" / f"{name}.partial.h5").write_bytes(b"not a recording\n")
    result = compacta_cli(["campaign", "run", str(table), "--out", str(out), "--workers", "1", "--no-report"],
                          env, timeout=600)
    assert result.returncode == 0, result.stderr
    record = json.loads((out / "runs" / f"{name}.compaction.json").read_text())["compaction"]
    assert "not an HDF5 file" in record["partial_refused"] and record["resumed_at_step"] == 0
    assert comparable_records(out / "runs" / f"{name}.h5") == full
    assert not (out / "runs" / f"{name}.partial.h5").exists()
