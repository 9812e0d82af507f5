"""Mean ± standard error over seeds of the headline statistics of several `compacta analyze --json` files:
the onset (the last unjammed density), rho_c, Z_c, theta, beta, K and the bulk crystalline fraction of the
last analysed state, as one Markdown table row per file and a last row for the ensemble.
The study's elastic control (studies/study.md):

    for s in 1 2 3 4; do
        build/bin/compacta compact --preset 6k --seed $s --law hertz --rho-max 0.95 --out hertz6k_s$s.h5
        build/bin/compacta analyze hertz6k_s$s.h5 --json hertz6k_s$s.json --quiet
    done
    PYTHONPATH=build/python:py /usr/bin/python3 bench/analysis_ensemble.py hertz6k_s*.json

--cooper-eaton adds Cooper and Eaton's parameters: the analysis's own fit where it has one, else the same fit
(compacta.stats.cooper_eaton, on the same loaded states of the loading branch) made here from its curve, so
that analyses written before the fit existed get it too.
"""
from __future__ import annotations

import argparse
import json
import os

import numpy as np

from compacta.campaign.curves import headline, moments, run_curve
from compacta.campaign.summary import fitted_row
from compacta.stats import cooper_eaton

COLUMNS = (("onset", "last unjammed ρ"), ("rho_c", "ρ_c"), ("Z_c", "Z̄_c"), ("theta", "θ"), ("beta", "β"),
           ("K", "K [Pa]"), ("crystalline_final", "bulk crystalline fraction (last state)"))


def near_onset_slope(curve: dict, low: float, high: float):
    """d ln sigma / d ln(rho - rho_c) over the loaded states of the curve (its loading branch) with
    low <= rho - rho_c <= high."""
    if curve["rho_c"] is None:
        return None
    excess, sigma = np.asarray(curve["rho"]) - curve["rho_c"], np.asarray(curve["sigma"])
    keep = np.asarray(curve["loaded"], bool) & (sigma > 0) & (excess >= low) & (excess <= high)
    if keep.sum() < 3:
        return None
    return float(np.polyfit(np.log(excess[keep]), np.log(sigma[keep]), 1)[0])


COOPER_EATON = (("ce_a_1", "C–E a_1"), ("ce_k_1", "k_1 [Pa]"), ("ce_a_2", "a_2"), ("ce_k_2", "k_2 [Pa]"),
                ("ce_a_sum", "a_1 + a_2"), ("ce_r_squared", "C–E R²"), ("ce_f_at_rho_c", "F at ρ_c"))


def cooper_eaton_row(analysis: dict, curve: dict) -> dict:
    """ce_* of COOPER_EATON: the analysis's Cooper-Eaton fit, or that fit made from the curve's loaded states."""
    equations = analysis.get("compaction_equations", {})
    fit = equations.get("cooper_eaton")
    if fit is None and curve["initial_density"] is not None:
        # the window the analysis fitted Heckel's line in, so that the fit is the one analyze makes
        window = equations.get("heckel", {}).get("fit", {}).get("requested_pressure_range") or [None, None]
        keep = np.asarray(curve["loaded"], bool)
        fit = cooper_eaton.fit_json(np.asarray(curve["rho"])[keep], np.asarray(curve["sigma"])[keep],
                                    curve["initial_density"], tuple(window))
    if fit is None or "error" in fit:
        return {key: None for key, _ in COOPER_EATON}
    out = {f"ce_{name}": fit[name]["value"] for name in ("a_1", "k_1", "a_2", "k_2", "a_sum")}
    out["ce_r_squared"] = fit["fit"]["r_squared"]
    # F at the jamming point, which a_1 (the jump at the onset) is read against
    out["ce_f_at_rho_c"] = (None if curve["rho_c"] is None or curve["initial_density"] is None else
                            float(cooper_eaton.fractional_compaction(curve["rho_c"], curve["initial_density"])))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("analyses", nargs="+", help="`compacta analyze --json` files, one per seed")
    ap.add_argument("--near-onset", type=float, nargs=2, metavar=("LOW", "HIGH"),
                    help="also the pressure's log-log slope over LOW <= rho - rho_c <= HIGH")
    ap.add_argument("--cooper-eaton", action="store_true", help="also Cooper and Eaton's parameters")
    args = ap.parse_args()
    columns = list(COLUMNS)
    if args.near_onset:
        low, high = args.near_onset
        columns.append(("near_onset", f"slope of ln σ, {low:g} ≤ ρ − ρ_c ≤ {high:g}"))
    if args.cooper_eaton:
        columns.extend(COOPER_EATON)
    rows = []
    for path in args.analyses:
        with open(path) as f:
            analysis = json.load(f)
        curve = run_curve({"name": path, "m": None, "seed": None}, analysis)
        row = headline(fitted_row(analysis), curve)  # the statistics a campaign summary gives a run
        if args.near_onset:
            row["near_onset"] = near_onset_slope(curve, *args.near_onset)
        if args.cooper_eaton:
            row.update(cooper_eaton_row(analysis, curve))
        rows.append((path, row))
    print("| run | " + " | ".join(title for _, title in columns) + " |")
    print("|---|" + "---|" * len(columns))
    show = lambda v: "–" if v is None else f"{v:.4g}"  # noqa: E731
    for path, row in rows:
        print(f"| {os.path.basename(path)} | " + " | ".join(show(row[key]) for key, _ in columns) + " |")
    cells = []
    for key, _ in columns:
        stats = moments([row[key] for _, row in rows if row[key] is not None])
        cells.append("–" if not stats or stats["std"] is None else f"{stats['mean']:.4g} ± {stats['sem']:.2g}")
    print(f"| mean ± SEM ({len(rows)} seeds) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
