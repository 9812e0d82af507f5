"""Every run of a campaign in one compact Markdown table: bed, m, seed, its state (with its progress and the
reason it is left, for a run not done), the onset, rho_c, theta, beta, K/kappa and its compaction CPU.
The study's report (studies/study.md) carries this table for the whole study:

    build/bin/compacta campaign report study/
    PYTHONPATH=build/python:py /usr/bin/python3 bench/study_table.py study/summary.json
"""
from __future__ import annotations

import argparse
import json

from compacta.campaign.overview import describe_left

BED_ORDER = {"6k": 0, "20k": 1, "40k": 2}


def _value(entry, digits=4) -> str:
    value = entry.get("value") if isinstance(entry, dict) else None
    return "–" if value is None else f"{value:.{digits}g}"


def rows(summary: dict) -> list:
    out = []
    for row in sorted(summary["runs"], key=lambda r: (BED_ORDER.get(r["bed"], 9), r["bed"], r["m"], r["seed"])):
        state = row["state"]
        if state == "failed":
            state = f"failed: {row['error'].get('type')}: {str(row['error'].get('message'))[:80]}"
        elif state != "done":
            state = "; ".join(part for part in (state, describe_left(row)) if part)
        onset = (row.get("onset") or {}).get("last_unjammed_rho")
        cpu = (row.get("timing") or {}).get("compaction_cpu_seconds")
        out.append(f"| {row['bed']} | {row['m']:g} | {row['seed']} | {state} | "
                   f"{'–' if onset is None else f'{onset:.4f}'} | {_value(row.get('rho_c'))} | "
                   f"{_value(row.get('theta'), 3)} | {_value(row.get('beta'))} | {_value(row.get('K_over_kappa'), 3)} | "
                   f"{'–' if cpu is None else f'{cpu:.0f}'} |")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("summary", help="a campaign's summary.json (compacta campaign report)")
    args = ap.parse_args()
    with open(args.summary) as f:
        summary = json.load(f)
    counts = summary["counts"]
    print(", ".join(f"{counts[k]} {k}" for k in ("done", "running", "failed", "pending")) +
          f" of {len(summary['runs'])} runs")
    print()
    print("| bed | m | seed | state | onset | ρ_c | θ | β | K/κ | compaction CPU [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows(summary)))


if __name__ == "__main__":
    main()
