"""Two Markdown tables of studies/study.md from a campaign's summary.json.

Default: every run of the campaign, one row each: bed, m, seed, its state (with its progress and the reason it
is left, for a run not done), the onset, rho_c, theta, beta, K/kappa and its compaction CPU.

--sizes: the beds side by side for the statistics the report discusses, one column per m that two beds share:
each cell "smaller bed, larger bed (z)", z from the summary's sizes table (the difference over sqrt(2) times
the pooled seed-to-seed standard deviation; doc/campaign.md).

    build/bin/compacta campaign report study/
    PYTHONPATH=build/python:py /usr/bin/python3 bench/study_table.py study/summary.json [--sizes 6k 20k]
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


# The statistics of the report's bed-size table, as the summary's sizes table names them; "(last)": at rho_max.
SIZE_ROWS = (("onset", "onset", 4), ("rho_c", "ρ_c", 4), ("rho_bulk_onset", "ρ bulk (onset)", 4),
             ("rho_wall_onset", "ρ wall zone (onset)", 4), ("Z_c", "Z̄_c", 3),
             ("Z_network_onset", "Z̄ network (onset)", 3), ("theta", "θ", 3), ("beta", "β", 3),
             ("K_over_kappa", "K/κ", 3), ("crystalline_final", "crystalline (last)", 3),
             ("forces_pp_alpha_last", "α forces pp (last)", 3), ("forces_pw_alpha_last", "α forces pw (last)", 3),
             ("radii_pp_alpha_last", "α radii pp (last)", 3), ("radii_pw_alpha_last", "α radii pw (last)", 3),
             ("fabric_all_a20_last", "a20 all (last)", 3), ("fabric_strong_a20_last", "a20 strong (last)", 3))


def _signed(value: float, digits: int) -> str:
    return f"{value:.{digits}f}".replace("-", "−")


def size_rows(sizes: dict, small: str, large: str) -> list:
    """The bed-size table: a header and one row per statistic of SIZE_ROWS, over the m both beds have."""
    entries = [e for e in sizes["by_m"] if small in e["beds"] and large in e["beds"]]
    out = ["| statistic | " + " | ".join(f"m = {e['m']:g}: {small}, {large} (z)" for e in entries) + " |",
           "|---|" + "---|" * len(entries)]
    for key, label, digits in SIZE_ROWS:
        cells = []
        for e in entries:
            a, b = (e["beds"][bed].get(key, {}).get("mean") for bed in (small, large))
            pair = next((p for p in e["pairs"] if p["from"] == small and p["to"] == large), {})
            z = (pair.get(key) or {}).get("z")
            if a is None or b is None:
                cells.append("–")
            else:
                cells.append(f"{_signed(a, digits)}, {_signed(b, digits)} "
                             f"({'–' if z is None else ('+' if z >= 0 else '') + _signed(z, 1)})")
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("summary", help="a campaign's summary.json (compacta campaign report)")
    ap.add_argument("--sizes", nargs=2, metavar=("SMALL", "LARGE"), default=None,
                    help="print the bed-size table of these two beds instead (e.g. 6k 20k)")
    args = ap.parse_args()
    with open(args.summary) as f:
        summary = json.load(f)
    if args.sizes:
        print("\n".join(size_rows(summary["sizes"], *args.sizes)))
        return
    counts = summary["counts"]
    print(", ".join(f"{counts[k]} {k}" for k in ("done", "running", "failed", "pending")) +
          f" of {len(summary['runs'])} runs")
    print()
    print("| bed | m | seed | state | onset | ρ_c | θ | β | K/κ | compaction CPU [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows(summary)))


if __name__ == "__main__":
    main()
