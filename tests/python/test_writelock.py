"""One writer per recording (compacta.writelock): while a run writes its recording, `compacta resume` of it and a
second `compacta compact` onto it are refused with the file's name and the writer's PID, and the writer's
records stay its own; once the writer has ended (however it ended) the file is free again. Taking the lock
clears what killed writers left beside the file, and only theirs."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)

from compacta import packing, presets, writelock  # noqa: E402

R = 220e-6


@pytest.fixture(scope="module")
def bed_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("lock") / "bed.h5"
    presets.bed_file_save(packing.deposit(150, 3e-3, R, seed=3), str(path))
    return str(path)


def _env():
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("COMPACTA_DEBUG", None)
    return env


def _start_writer(launcher, bed_file, out):
    """A compaction slow enough to be caught writing (the fine schedule to rho = 0.9, a few seconds)."""
    writer = subprocess.Popen([launcher, "compact", "--quiet", "--bed", bed_file, "--rho-max", "0.9",
                               "--jamming-span", "0.3", "--out", str(out)], env=_env(),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while writelock.holder(out) is None or not os.path.exists(out):
        assert writer.poll() is None, writer.communicate()
        assert time.time() < deadline, "the writer did not start"
        time.sleep(0.02)
    return writer


SECOND_WRITERS = [["resume", "{out}"], ["resume", "{out}", "--rho-max", "0.6"], ["resume", "{out}", "--out", "{other}"],
                  ["compact", "--bed", "{bed}", "--out", "{out}"]]


def test_second_writer_is_refused_while_the_first_runs(launcher, bed_file, tmp_path):
    out, other = tmp_path / "live.h5", tmp_path / "other.h5"
    writer = _start_writer(launcher, bed_file, out)
    # Stopped (SIGSTOP) while the second commands run, the writer holds its lock however slowly they start on a
    # loaded machine; a stopped process is alive, and the lock is its own.
    os.kill(writer.pid, signal.SIGSTOP)
    try:
        seconds = []
        for command in SECOND_WRITERS:
            argv = [a.format(out=out, other=other, bed=bed_file) for a in command]
            seconds.append(subprocess.run([launcher, *argv, "--quiet"], env=_env(), capture_output=True,
                                          text=True, timeout=120))
        assert writer.poll() is None, "the writer ended before the second commands ran: the test proves nothing"
    finally:
        os.kill(writer.pid, signal.SIGCONT)
        stdout, stderr = writer.communicate(timeout=300)
    for command, second in zip(SECOND_WRITERS, seconds):
        assert second.returncode == 2, (command, second.stderr)
        line = second.stderr.strip().splitlines()[-1]
        assert "Traceback" not in second.stderr
        assert "live.h5" in line and "being written by process" in line and str(writer.pid) in line, line
    assert not other.exists()
    # The writer's file is whole: every record it said it made.
    assert writer.returncode == 0, stderr
    done = [s for s in stdout.splitlines() if s.startswith("done:")][0]
    with compacta.open(out) as rec:
        assert done.startswith(f"done: {len(rec)} steps"), (done, len(rec))
        assert abs(rec.observable("density")[-1] - 0.9) < 1e-9
    assert writelock.holder(out) is None and not os.path.exists(writelock.lock_path(out))


def test_lock_of_a_killed_writer_is_free(launcher, bed_file, tmp_path):
    """SIGKILL leaves the lock file behind, unlocked: resume takes it and continues the run."""
    out = tmp_path / "killed.h5"
    writer = _start_writer(launcher, bed_file, out)
    time.sleep(0.5)
    writer.send_signal(signal.SIGKILL)
    writer.communicate(timeout=30)
    assert os.path.exists(writelock.lock_path(out)) and writelock.holder(out) is None
    resumed = subprocess.run([launcher, "resume", str(out), "--rho-max", "0.6", "--quiet"], env=_env(),
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0 or "already at rho_max" in resumed.stderr, resumed.stderr
    assert not os.path.exists(writelock.lock_path(out))


def test_in_process_lock_is_shared_and_released(tmp_path):
    path = tmp_path / "r.h5"
    first = writelock.acquire(path)
    second = writelock.acquire(path)
    assert first is second and writelock.holder(path) == os.getpid()
    first.release()
    assert os.path.exists(writelock.lock_path(path))
    second.release()
    assert writelock.holder(path) is None and not os.path.exists(writelock.lock_path(path))


def test_another_process_holding_the_lock_is_named(tmp_path):
    path = tmp_path / "r.h5"
    code = f"import sys, time; from compacta import writelock; writelock.acquire({str(path)!r}); print('held', " \
           f"flush=True); time.sleep(30)"
    env = dict(_env(), PYTHONPATH=os.pathsep.join(sys.path))
    holder = subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert writelock.holder(path) == holder.pid
        with pytest.raises(ValueError, match=f"being written by process {holder.pid}"):
            writelock.acquire(path)
        with pytest.raises(ValueError, match=f"process {holder.pid}"):
            compacta.Hdf5Recorder(str(path))
    finally:
        holder.kill()
        holder.wait()
    writelock.acquire(path).release()


def test_stale_temporaries_of_dead_writers_are_removed(tmp_path):
    """`.NAME.creating-PID` of a dead PID goes when the next writer takes the lock; a live PID's stays."""
    path = tmp_path / "r.h5"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    stale = [tmp_path / f".r.h5.creating-{dead}", tmp_path / f".r.h5.resuming-{dead}"]
    live = tmp_path / f".r.h5.creating-{os.getppid()}"
    other = tmp_path / f".s.h5.creating-{dead}"
    for p in (*stale, live, other):
        p.write_bytes(b"x")
    writelock.acquire(path).release()
    assert not any(p.exists() for p in stale)
    assert live.exists() and other.exists()


def test_filesystem_without_flock_is_not_refused(tmp_path, monkeypatch):
    """Where flock is not supported (ENOLCK on some network mounts) a writer runs unguarded, leaving nothing."""
    import errno
    import fcntl

    def no_locks(fd, operation):
        raise OSError(errno.ENOLCK, "No locks available")
    monkeypatch.setattr(fcntl, "flock", no_locks)
    path = tmp_path / "r.h5"
    lock = writelock.acquire(path)
    lock.release()
    assert not os.path.exists(writelock.lock_path(path))
