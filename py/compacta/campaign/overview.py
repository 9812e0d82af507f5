"""`compacta campaign status DIR`: each planned run's state (done, running, failed, pending) and the totals.

A run is done when its analysis JSON is complete, failed when it has an error record, running when the live
client of the directory reports it on a worker, pending otherwise (including the runs of a killed client).
"""
from __future__ import annotations

import time

from .store import CampaignDirectory

STATES = ("done", "running", "failed", "pending")


def collect(directory) -> dict:
    directory = directory if isinstance(directory, CampaignDirectory) else CampaignDirectory(directory)
    rows = []
    for run, state in directory.states():
        spec = run["spec"]
        row = {"name": run["name"], "bed": spec["bed"]["name"], "m": spec["law"]["m"], "seed": spec["bed"]["seed"],
               "state": state}
        if state == "done":
            campaign = directory.load_analysis(run["name"], run["hash"])["campaign"]
            row["seconds"] = campaign.get("seconds")
            row["final_rho"] = campaign.get("compaction", {}).get("final", {}).get("density")
        elif state == "failed":
            error = directory.load_error(run["name"], run["hash"]) or {}
            row["error"] = f"{error.get('type')}: {error.get('message')}"
        rows.append(row)
    client = directory.client()
    return {"counts": {s: sum(r["state"] == s for r in rows) for s in STATES}, "runs": rows,
            "client": client}


def format_status(info: dict) -> str:
    lines = [f"{'run':<40} {'state':<8} {'rho':>7} {'seconds':>8}  error"]
    for row in info["runs"]:
        rho = f"{row['final_rho']:.4f}" if row.get("final_rho") is not None else ""
        seconds = f"{row['seconds']:.1f}" if row.get("seconds") is not None else ""
        lines.append(f"{row['name']:<40} {row['state']:<8} {rho:>7} {seconds:>8}  {row.get('error', '')[:120]}")
    counts = info["counts"]
    lines.append(", ".join(f"{counts[s]} {s}" for s in STATES) + f" of {len(info['runs'])}")
    client = info["client"]
    if client:
        lines.append(f"client pid {client['pid']} on {client['host']}, running for "
                     f"{time.time() - client['started']:.0f} s")
    return "\n".join(lines)
