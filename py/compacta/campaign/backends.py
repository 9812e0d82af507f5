"""Where runs execute: a local process pool (the default) or an existing dask.distributed cluster.

Both hand out futures of worker.execute(...) and tell the runner which runs have started: a worker announces
a run when it begins it (a multiprocessing queue locally, dask's Pub/Sub on a cluster), because a submitted
future is not yet a running one (the pool and the scheduler queue work ahead of the workers).
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
import time
from pathlib import Path
import ctypes

from . import worker

_START_QUEUE = None
START_TOPIC = "compacta-campaign-start"


def _die_with_parent() -> None:
    """Linux: the kernel kills this process when the client dies, so a killed campaign leaves no orphan
    computing runs that the restarted campaign computes again."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def _local_init(start_queue) -> None:
    global _START_QUEUE
    _START_QUEUE = start_queue
    _die_with_parent()
    worker.single_thread_environment()


def _local_task(spec_json, name, tmp_dir, versions, recording, partial):
    _START_QUEUE.put(name)
    return worker.execute(spec_json, name, tmp_dir, versions, recording, partial)


def _dask_task(spec_json, name, tmp_dir, versions, recording, partial):
    from distributed import Pub
    Pub(START_TOPIC).put(name)
    return worker.execute(spec_json, name, tmp_dir, versions, recording, partial)


class LocalPool:
    """`workers` single-threaded processes on this machine; they write recordings next to the campaign's
    files (tmp_dir) and the client renames them into place."""

    kind = "local pool"

    def __init__(self, workers: int | None = None):
        self.workers = int(workers or os.cpu_count() or 1)
        if self.workers < 1:
            raise ValueError(f"--workers must be at least 1, got {workers}")
        worker.single_thread_environment()    # inherited by the spawned workers before numpy loads
        context = multiprocessing.get_context("spawn")   # no forked copy of the client's state
        self._starts = context.SimpleQueue()
        self._executor = concurrent.futures.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=context, initializer=_local_init, initargs=(self._starts,))

    def submit(self, spec_json, name, tmp_dir, versions=None, recording=None, partial=None):
        """recording: the path of the run's existing recording, to analyse it without compacting; partial:
        the path of a killed compaction's recording, to resume it."""
        return self._executor.submit(_local_task, spec_json, name, tmp_dir, versions,
                                     None if recording is None else str(recording),
                                     None if partial is None else str(partial))

    def wait(self, futures, timeout: float):
        done, _ = concurrent.futures.wait(futures, timeout=timeout, return_when=concurrent.futures.FIRST_COMPLETED)
        return done

    def started(self) -> list:
        names = []
        while not self._starts.empty():
            names.append(self._starts.get())
        return names

    def close(self) -> None:
        self._executor.shutdown(wait=True, cancel_futures=True)

    def terminate(self) -> None:
        """Stop the workers now (an interrupted campaign): their runs are lost, the finished ones are not."""
        for process in list(getattr(self._executor, "_processes", {}).values()):  # no public API for this
            process.terminate()
        self._executor.shutdown(wait=False, cancel_futures=True)


class DaskCluster:
    """An existing dask.distributed cluster (`dask-scheduler` and `dask-worker --nthreads 1` started by hand).
    By default workers send the recording's bytes back and the client writes them (no shared filesystem is
    assumed); with workers_write=True they write next to the campaign's files, which must then be the same
    path on every worker."""

    kind = "dask cluster"

    def __init__(self, address: str, workers_write: bool = False, timeout: float = 30):
        try:
            from distributed import Client, Sub
        except ImportError as err:
            raise RuntimeError(f"--scheduler needs dask.distributed (Debian: python3-distributed): {err}") from None
        try:
            self._client = Client(address, timeout=timeout)
        except OSError as err:
            raise OSError(f"cannot reach the dask scheduler at {address}: {err}") from None
        self.workers_write = workers_write
        self.workers = max(1, sum(w.get("nthreads", 1) for w in self._client.scheduler_info()["workers"].values()))
        self._sub = Sub(START_TOPIC, client=self._client)

    def submit(self, spec_json, name, tmp_dir, versions=None, recording=None, partial=None):
        """recording: the path of the run's existing recording; its bytes go to the worker unless the workers
        see the campaign directory (workers_write). partial: a killed compaction's recording, resumed only by
        workers that see the campaign directory (the others compact from the start)."""
        if recording is not None:
            recording = str(recording) if self.workers_write else Path(recording).read_bytes()
        partial = str(partial) if partial is not None and self.workers_write else None
        return self._client.submit(_dask_task, spec_json, name, tmp_dir if self.workers_write else None, versions,
                                   recording, partial, key=f"compacta-run-{name}", pure=False)

    def wait(self, futures, timeout: float):
        # Polling future.done() rather than distributed.wait(timeout=...): a timed-out wait leaves an
        # unretrieved asyncio TimeoutError behind on every poll.
        deadline = time.monotonic() + timeout
        while True:
            done = {f for f in futures if f.done()}
            if done or time.monotonic() >= deadline:
                return done
            time.sleep(0.05)

    def started(self) -> list:
        names = []
        while True:
            try:
                names.append(self._sub.get(timeout=0))
            except Exception:  # noqa: BLE001 - an empty subscription raises a TimeoutError
                return names

    def close(self) -> None:
        self._client.close()          # releases the futures: the scheduler drops runs not yet finished

    def terminate(self) -> None:
        self.close()


def result_of(future):
    """A worker's result dict; an exception outside execute (a lost worker, an unpicklable result) becomes a
    failed result so the campaign goes on."""
    try:
        return future.result()
    except Exception as err:  # noqa: BLE001
        return {"status": "failed", "error": {"type": type(err).__name__, "message": str(err),
                                              "stage": "execution", "traceback": ""}}
