"""`compacta campaign status DIR`: each planned run's state (done, running, failed, pending) and the totals.

A run is done when its analysis JSON is complete, failed when it has an error record, running when the live
client of the directory reports it on a worker, pending otherwise (including the runs of a killed client).
The plan is the whole table of the last `campaign run`, whatever beds it selected. A run that is not done
shows how far it has compacted (the records and density of the recording its worker writes, or of the partial
recording it will resume from) and its note, the reason it is left (`campaign note`, notes.py).
"""
from __future__ import annotations

import time

from .notes import RunNotes
from .store import CampaignDirectory

STATES = ("done", "running", "failed", "pending")


def run_seconds(campaign: dict) -> float | None:
    """Wall seconds of a done run (its analysis's `campaign` entry): its worker's, plus those of the compaction
    it reused when it was only analysed (a new analysis, or --reanalyse), so that the figure stays the run's
    and not its last analysis'. Status and the summary's timing both give this."""
    seconds = campaign.get("seconds")
    compaction = (campaign.get("compaction") or {}).get("seconds")
    if seconds is None or not campaign.get("analysis_only") or compaction is None:
        return seconds
    return seconds + compaction


def collect(directory) -> dict:
    directory = directory if isinstance(directory, CampaignDirectory) else CampaignDirectory(directory)
    notes, warnings = RunNotes(directory).read()
    rows = []
    for run, state in directory.states():
        spec = run["spec"]
        row = {"name": run["name"], "bed": spec["bed"]["name"], "m": spec["law"]["m"], "seed": spec["bed"]["seed"],
               "state": state}
        if state == "done":
            campaign = directory.load_analysis(run["name"], run["hash"])["campaign"]
            row["seconds"] = run_seconds(campaign)
            row["final_rho"] = campaign.get("compaction", {}).get("final", {}).get("density")
        else:
            if state == "failed":
                error = directory.load_error(run["name"], run["hash"]) or {}
                row["error"] = f"{error.get('type')}: {error.get('message')}"
            row.update(left(directory, run, state, notes))
        rows.append(row)
    client = directory.client()
    return {"counts": {s: sum(r["state"] == s for r in rows) for s in STATES}, "runs": rows,
            "client": client, "warnings": warnings}


def left(directory: CampaignDirectory, run: dict, state: str, notes: dict) -> dict:
    """What status and the report say of a run that is not done, besides its error: its progress, its note."""
    out = {}
    progress = directory.progress(run["name"], running=state == "running")
    if progress is not None:
        out["progress"] = progress
    if run["name"] in notes:
        out["note"] = notes[run["name"]]["reason"]
    return out


def describe_left(row: dict) -> str:
    """The progress and note of a run that is not done, in one line ("" for a done run)."""
    parts = []
    progress = row.get("progress")
    if progress:
        rho = "" if progress.get("rho") is None else f" to rho {progress['rho']:.4f}"
        verb = "compacting" if progress["source"] == "running" else "partial, resumes"
        parts.append(f"{verb}: {progress['records']} records{rho}")
    if row.get("note"):
        parts.append(f"note: {row['note']}")
    return "; ".join(parts)


def format_status(info: dict) -> str:
    lines = [f"{'run':<40} {'state':<8} {'rho':>7} {'seconds':>8}  error, progress, note"]
    for row in info["runs"]:
        rho = f"{row['final_rho']:.4f}" if row.get("final_rho") is not None else ""
        seconds = f"{row['seconds']:.1f}" if row.get("seconds") is not None else ""
        detail = "; ".join(part for part in (row.get("error", "")[:120], describe_left(row)) if part)
        lines.append(f"{row['name']:<40} {row['state']:<8} {rho:>7} {seconds:>8}  {detail}")
    counts = info["counts"]
    lines.append(", ".join(f"{counts[s]} {s}" for s in STATES) + f" of {len(info['runs'])}")
    lines.extend(f"warning: {text}" for text in info.get("warnings", []))
    client = info["client"]
    if client:
        lines.append(f"client pid {client['pid']} on {client['host']}, running for "
                     f"{time.time() - client['started']:.0f} s")
    return "\n".join(lines)
