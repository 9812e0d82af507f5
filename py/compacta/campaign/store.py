"""The campaign directory: one recording and one analysis per run, named by the run's hash::

    DIR/campaign.toml          the table the last `campaign run` used
    DIR/plan.json              all its runs, whatever that client selected: name, hash, complete settings
                               (status and report take the runs from this)
    DIR/runs/NAME.h5           the recording (doc/file-format.md)
    DIR/runs/NAME.compaction.json   written once the recording is in place: compaction hash, steps, seconds,
                               final state; a run that has it is only analysed again when its analysis
                               settings change (NAME: bed, m, seed and the compaction hash, identity.py)
    DIR/runs/NAME.json         the analysis (doc/statistics.md) plus a "campaign" key; its presence marks the
                               run done, so it is written last, atomically (temporary file + rename)
    DIR/runs/NAME.error.json   a failed run: exception type, message, traceback, where it stopped
    DIR/runs/NAME.curve.txt    the compaction curve as `compacta compact` prints it
    DIR/runs/NAME.partial.h5   the complete records of a compaction whose client or worker was killed; the
                               next `campaign run` resumes the run from its last record (compacta.resume)
    DIR/notes.json             why runs are left (`campaign note`, notes.py; the client never writes it)
    DIR/log.jsonl              one line per event (submitted, done, failed) with time, host and pid
    DIR/client.json            the running client: pid, host, the runs on workers now
    DIR/summary.json, DIR/summary.md, DIR/figures/   written by `campaign report` (and at the end of `run`)

Only the client writes these files, notes.json aside; workers hand their results back (a local pool's
workers, and a cluster's with --workers-write, leave the recording in a DIR/runs/.tmp-* file that the client
renames). A lock file lets one client at a time run a campaign directory.
"""
from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import socket
import time
from pathlib import Path

from ..atomic import write_atomic
from .. import writelock
from ..writelock import process_alive as _alive
from .table import CampaignError
from ..recording import Recording, RecordingError

PLAN_FORMAT = "compacta-campaign-plan"
PLAN_VERSION = 1
# The recording a worker writes while it compacts (worker.execute): .tmp-NAME-PID.h5.
WORKER_RECORDING = re.compile(r"^\.tmp-(?P<name>.+)-(?P<pid>[0-9]+)\.h5$")


def write_json(path: Path, value) -> None:
    write_atomic(path, json.dumps(value, indent=1, allow_nan=False) + "\n")


class CampaignDirectory:
    def __init__(self, root):
        self.root = Path(root)
        self.runs_dir = self.root / "runs"
        self.figures_dir = self.root / "figures"

    # ---- paths
    def recording(self, name: str) -> Path:
        return self.runs_dir / f"{name}.h5"

    def analysis(self, name: str) -> Path:
        return self.runs_dir / f"{name}.json"

    def error(self, name: str) -> Path:
        return self.runs_dir / f"{name}.error.json"

    def curve(self, name: str) -> Path:
        return self.runs_dir / f"{name}.curve.txt"

    def partial(self, name: str) -> Path:
        return self.runs_dir / f"{name}.partial.h5"

    def compaction_record(self, name: str) -> Path:
        return self.runs_dir / f"{name}.compaction.json"

    @property
    def plan_path(self) -> Path:
        return self.root / "plan.json"

    @property
    def client_path(self) -> Path:
        return self.root / "client.json"

    @property
    def log_path(self) -> Path:
        return self.root / "log.jsonl"

    # ---- the plan
    def create(self, campaign, planned: list) -> None:
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        write_atomic(self.root / "campaign.toml", campaign.source)
        write_json(self.plan_path, {"format": PLAN_FORMAT, "format_version": PLAN_VERSION, "name": campaign.name,
                                    "runs": planned})

    def plan(self) -> dict:
        if not self.plan_path.exists():
            raise CampaignError(f"{self.root}: not a campaign directory (no plan.json; "
                                f"'compacta campaign run TABLE --out {self.root}' makes one)")
        try:
            plan = json.loads(self.plan_path.read_text())
        except (OSError, ValueError) as err:
            raise CampaignError(f"{self.plan_path}: unreadable ({err})") from None
        if plan.get("format") != PLAN_FORMAT or plan.get("format_version") != PLAN_VERSION:
            raise CampaignError(f"{self.plan_path}: not a version-{PLAN_VERSION} campaign plan")
        return plan

    # ---- run state
    def load_analysis(self, name: str, digest: str) -> dict | None:
        """The run's analysis when it is complete (and belongs to this hash), else None."""
        path = self.analysis(name)
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            return None
        if data.get("campaign", {}).get("hash") != digest or not self.recording(name).exists():
            return None
        return data

    def load_error(self, name: str, digest: str) -> dict | None:
        """The run's error record when it failed with these settings (digest: the run hash), else None."""
        try:
            data = json.loads(self.error(name).read_text())
        except (OSError, ValueError):
            return None
        return data if data.get("hash") == digest else None

    def load_compaction(self, name: str, compaction_digest: str) -> dict | None:
        """The record of a finished compaction whose recording is in place (for these compaction settings),
        else None: such a run needs only its analysis."""
        try:
            data = json.loads(self.compaction_record(name).read_text())
        except (OSError, ValueError):
            return None
        if data.get("compaction_hash") != compaction_digest or not self.recording(name).exists():
            return None
        return data

    def is_done(self, name: str, digest: str) -> bool:
        return self.load_analysis(name, digest) is not None

    def client(self) -> dict | None:
        """The running client's record, or None when there is none (or it died: pid gone on this host)."""
        try:
            data = json.loads(self.client_path.read_text())
        except (OSError, ValueError):
            return None
        if data.get("host") == socket.gethostname() and not _alive(int(data.get("pid", -1))):
            return None
        return data

    def states(self) -> list:
        """[(planned run, state)] with state one of done, failed, running, pending."""
        plan = self.plan()
        client = self.client()
        running = set(client.get("running", [])) if client else set()
        out = []
        for run in plan["runs"]:
            if self.is_done(run["name"], run["hash"]):
                state = "done"
            elif run["name"] in running:
                state = "running"
            elif self.load_error(run["name"], run["hash"]) is not None:
                state = "failed"
            else:
                state = "pending"
            out.append((run, state))
        return out

    def progress(self, name: str, running: bool) -> dict | None:
        """How far a run that is not done has compacted: {records, rho, source}. For a run on a worker now
        (`running`), from the recording the worker writes ("running"; a local pool's, or a cluster's with
        --workers-write); else from what the next client resumes from ("partial": the partial recording, or a
        recording a stopped worker left). None without records."""
        candidates = [self.partial(name)] + list(self.runs_dir.glob(f".tmp-{name}-*.h5"))
        best = None
        for path in candidates:
            reached = _reached(path)
            if reached is not None and (best is None or reached["records"] > best["records"]):
                best = reached
        if best is None:
            return None
        return {**best, "source": "running" if running else "partial"}

    # ---- writing results (client only)
    def store(self, run: dict, result: dict) -> str:
        """Write a worker's result; returns "done" or "failed". A finished compaction's recording is kept even
        when its analysis failed, so the next attempt only analyses it."""
        name = run["name"]
        if result.get("recording_bytes") is not None or result.get("recording_path"):
            if result.get("recording_bytes") is not None:
                write_atomic(self.recording(name), result["recording_bytes"])
            else:
                os.replace(result["recording_path"], self.recording(name))
            with contextlib.suppress(FileNotFoundError):
                self.partial(name).unlink()      # the run resumed from it has finished its compaction
            write_atomic(self.curve(name), result.get("curve", ""))
            write_json(self.compaction_record(name), {
                "run": name, "compaction_hash": run["compaction_hash"], "compaction": result["compaction"],
                "host": result.get("host"), "pid": result.get("pid")})
        if result["status"] != "done":
            write_json(self.error(name), {"run": name, "hash": run["hash"], "host": result.get("host"),
                                          "pid": result.get("pid"), "seconds": result.get("seconds"),
                                          **result["error"]})
            self.log("failed", name, host=result.get("host"), error=result["error"]["type"],
                     message=result["error"]["message"][:300])
            return "failed"
        record = self.load_compaction(name, run["compaction_hash"]) or {}
        analysis = dict(result["analysis"])
        analysis["source"] = {**analysis["source"], "path": self.recording(name).name}
        analysis["campaign"] = {"run": name, "hash": run["hash"], "compaction_hash": run["compaction_hash"],
                                "spec": run["spec"], "versions": run["versions"], "host": result["host"],
                                "pid": result["pid"], "seconds": result["seconds"],
                                "compaction": record.get("compaction"),
                                "compaction_host": record.get("host"),
                                "analysis_only": result.get("compaction") is None,
                                "analysis_seconds": analysis.get("timing", {}).get("seconds"),
                                "analysis_cpu_seconds": result.get("analysis_cpu_seconds")}
        with contextlib.suppress(FileNotFoundError):
            self.error(name).unlink()         # a retried run that now finished
        write_json(self.analysis(name), analysis)
        self.log("done", name, host=result["host"], seconds=result["seconds"],
                 analysis_only=result.get("compaction") is None)
        return "done"

    def log(self, event: str, name: str, **extra) -> None:
        line = json.dumps({"time": time.time(), "event": event, "run": name, "client_pid": os.getpid(), **extra})
        with open(self.log_path, "a") as handle:
            handle.write(line + "\n")

    def events(self) -> list:
        try:
            lines = self.log_path.read_text().splitlines()
        except FileNotFoundError:
            return []
        out = []
        for line in lines:
            with contextlib.suppress(ValueError):
                out.append(json.loads(line))     # a line cut by a kill is skipped
        return out

    def set_running(self, running, started: float) -> None:
        write_json(self.client_path, {"pid": os.getpid(), "host": socket.gethostname(), "started": started,
                                      "updated": time.time(), "running": sorted(running)})

    def clear_client(self) -> None:
        with contextlib.suppress(FileNotFoundError):
            self.client_path.unlink()

    def remove_stale_temporaries(self) -> None:
        """Temporary files of a killed client or its workers (only one client runs at a time). A worker's
        recording that holds complete records becomes the run's partial recording (the one with the most
        records, if a partial is there already), so that the run resumes where it stopped."""
        for path in self.runs_dir.glob(".tmp-*"):
            match = WORKER_RECORDING.match(path.name)
            if match and _records(path) > _records(self.partial(match["name"])):
                with contextlib.suppress(OSError):
                    os.replace(path, self.partial(match["name"]))
                    continue
            with contextlib.suppress(OSError):
                path.unlink()
        for path in self.runs_dir.glob("..tmp-*.lock"):      # writer locks (writelock.py) of those recordings
            writelock.remove_free_lock(path)

    @contextlib.contextmanager
    def exclusive(self):
        """One client per campaign directory."""
        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / ".lock", "a") as handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise CampaignError(f"{self.root}: another 'compacta campaign run' is using this directory") \
                    from None
            try:
                yield
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)


def _reached(path: Path) -> dict | None:
    """{records, rho} of a recording's complete records (rho: the last record's density); None if it has none
    or cannot be read (a recording a worker has only begun)."""
    if not path.exists():
        return None
    try:
        with Recording(path) as rec:
            if len(rec) == 0:
                return None
            density = rec.observables.get("density")
            return {"records": len(rec), "rho": None if density is None else float(density[-1])}
    except (RecordingError, OSError, KeyError, ValueError):
        return None


def _records(path: Path) -> int:
    """The complete records of a recording; 0 if there is none, or it cannot be read."""
    if not path.exists():
        return 0
    try:
        with Recording(path) as rec:
            return len(rec)
    except (RecordingError, OSError):
        return 0
