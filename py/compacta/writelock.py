"""One writer per recording: a lock beside the file that a recorder (and `compacta resume`, which replaces the
file) holds for as long as it writes, so that a second writer, in this process or another, is refused with
the file's name and the writer's PID instead of replacing records under it.

The lock is an flock(2) on `.NAME.lock` in the recording's folder, which holds the writer's PID. The kernel
releases it when the writer ends, however it ends (SIGKILL too), so a lock file left by a killed writer is
free to take. A lock file is removed by its holder on release; a process that opened it just before then
finds that the name no longer leads to the file it locked, and tries again.

Taking the lock also removes what killed writers left beside the recording: `.NAME.creating-PID` (a file the
recorder was still building) and `.NAME.resuming-PID` (a copy resume was making), but only when that PID no
longer runs."""
from __future__ import annotations

import atexit
import errno
import fcntl
import glob
import os

_HELD: dict[str, "WriterLock"] = {}  # realpath of the recording -> the lock this process holds on it


def lock_path(path) -> str:
    folder, name = os.path.split(os.path.realpath(os.fspath(path)))
    return os.path.join(folder, f".{name}.lock")


def holder(path) -> int | None:
    """The PID of the live process that writes `path`, or None (no writer, or one that has ended)."""
    key = os.path.realpath(os.fspath(path))
    if key in _HELD:
        return os.getpid()
    try:
        fd = os.open(lock_path(path), os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return _read_pid(fd)
    finally:
        os.close(fd)
    return None


class WriterLock:
    """The lock of one recording, taken with `acquire(path)`; `release()` once per acquire. fd -1: a lock that
    holds nothing (the filesystem has no flock)."""

    def __init__(self, path: str, fd: int):
        self.path, self.fd, self.count = path, fd, 1

    def release(self) -> None:
        self.count -= 1
        if self.count > 0 or self.fd < 0:
            return
        _HELD.pop(self.path, None)
        _remove(lock_path(self.path))  # while still locked: nobody holds a lock on a removed name
        os.close(self.fd)
        self.fd = -1


def acquire(path, what: str = "the recording") -> WriterLock:
    """The write lock of `path`; ValueError naming the file and the PID when another live process holds it.
    A second acquire in the same process shares the lock (the caller that prepared the file hands it to the
    recorder that appends to it)."""
    key = os.path.realpath(os.fspath(path))
    held = _HELD.get(key)
    if held is not None:
        held.count += 1
        return held
    name = lock_path(key)
    for _ in range(10):
        try:
            fd = os.open(name, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise ValueError(f"{what} {path}: cannot create its write lock {name} "
                             f"({err.strerror or err})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            pid = _read_pid(fd)
            os.close(fd)
            if err.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                # A filesystem without flock (some network mounts): no lock can be had there, and refusing
                # every run on it would be worse than the guard is worth.
                if pid is None:
                    _remove(name)
                return WriterLock(key, -1)
            who = f"process {pid}" if pid else "another process"
            raise ValueError(f"{what} {path} is being written by {who} (lock {name}): wait until that run "
                             f"has ended, or stop it, before writing this file") from None
        if _same_file(fd, name):
            break
        os.close(fd)  # the holder removed the name between our open and our lock: try the new one
    else:
        raise ValueError(f"{what} {path}: its write lock {name} keeps changing; another process is writing it")
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    lock = _HELD[key] = WriterLock(key, fd)
    remove_stale_temporaries(key)
    return lock


def _remove(name: str) -> None:
    try:
        os.unlink(name)
    except OSError:
        pass


def remove_free_lock(name) -> bool:
    """Remove the lock file `name` when no process holds it (one a killed writer left); True if removed. It is
    taken before it is removed, as its holder removes it on release, so a writer that opens it meanwhile finds
    that the name no longer leads to the file it locked and tries again (acquire)."""
    try:
        fd = os.open(os.fspath(name), os.O_RDWR)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False                      # a live writer holds it (or the filesystem has no flock)
    removed = _same_file(fd, os.fspath(name))
    if removed:
        _remove(os.fspath(name))
    os.close(fd)
    return removed


def remove_stale_temporaries(path: str) -> list[str]:
    """Removes `.NAME.creating-PID` and `.NAME.resuming-PID` beside `path` whose PID no longer runs."""
    folder, name = os.path.split(path)
    removed = []
    for kind in ("creating", "resuming"):
        for leftover in glob.glob(os.path.join(glob.escape(folder), f".{glob.escape(name)}.{kind}-*")):
            pid = leftover.rsplit("-", 1)[-1]
            if pid.isdigit() and not process_alive(int(pid)):
                try:
                    os.unlink(leftover)
                    removed.append(leftover)
                except OSError:
                    pass
    return removed


def process_alive(pid: int) -> bool:
    """True while a process of this PID runs on this machine (also when it is another user's)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _same_file(fd: int, name: str) -> bool:
    try:
        a, b = os.fstat(fd), os.stat(name)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode(errors="replace").strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


@atexit.register
def _release_all() -> None:
    for lock in list(_HELD.values()):
        lock.count = 1
        lock.release()
