"""Do two compaction paths give the same statistics? The ensembles of `bench/path_study.py ensemble` for two
settings (each a JSON-lines results file or several), compared statistic by statistic: mean ± standard error of
the mean over the seeds, and their difference in units of the combined standard error (|d| <= 2: the same within
two standard errors). The statistics: the jamming onset, rho_c, theta, beta and K of the fits (over the loaded
states up to --fit-rho-max), Z and sigma_up at each --densities, and the bulk crystalline fraction there.
studies/solver_onset.md reports the new default against the one before it:

    PYTHONPATH=build/python:py /usr/bin/python3 bench/default_statistics.py \\
        --before bench/out/baseline_2000.jsonl bench/out/baseline_6k.jsonl \\
        --after bench/out/newdef_2000.jsonl bench/out/newdef_6k.jsonl --densities 0.75 0.85
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import path_study  # noqa: E402  (the ensemble's reader, fits and structure statistics)
from compacta.stats import jamming  # noqa: E402
from compacta.stats.lsq import FitError  # noqa: E402


def run_statistics(entry, states_dir, cache, densities, fit_rho_max):
    """One run's statistics as a flat dict."""
    curve = entry["curve"]
    out = dict(path_study.curve_fits(curve, fit_rho_max))
    rho, sigma, z = (np.asarray(curve[k], float) for k in ("rho", "sigma", "Z"))
    loaded = np.asarray(curve["jammed"], bool) & np.isfinite(z) & (z > 0)
    if fit_rho_max is not None:
        loaded &= rho <= fit_rho_max + 1e-9
    if "rho_c" in out:
        try:
            out["K"] = float(np.exp(jamming.fit_pressure(rho[loaded], sigma[loaded], out["rho_c"]).value("log_K")))
        except FitError:
            pass
    structure = path_study.run_structure(entry, states_dir, cache)
    for d in densities:
        out[f"Z({d:g})"] = path_study.interpolate(curve, "Z", d)
        out[f"sigma_up({d:g})"] = path_study.interpolate(curve, "sigma", d)
        out[f"crystalline bulk({d:g})"] = structure.get(f"{d:g}", {}).get("crystalline_fraction_bulk", np.nan)
    out["CPU [s]"] = entry["cost"]["cpu"]
    out["iterations"] = entry["cost"]["iterations"]
    out["steps"] = entry["cost"]["steps"]
    return out


def groups(paths, densities, fit_rho_max):
    """(bed, m) -> list of per-run statistics, over the finished runs of every file."""
    found = {}
    for path in paths:
        states_dir = os.path.splitext(path)[0] + "_states"
        cache = {}
        for key, entry in path_study.Results(path).entries.items():
            if entry["cost"]["status"] != "ok":
                continue
            found.setdefault((key[0], key[2]), []).append(
                run_statistics(entry, states_dir, cache, densities, fit_rho_max))
    return found


def cell(mu, se, key):
    if not np.isfinite(mu):
        return "–"
    if key.startswith("sigma") or key == "K":
        return f"{mu:.3e} ± {se:.1e}"
    if key in ("CPU [s]", "iterations", "steps"):
        return f"{mu:.0f} ± {se:.0f}"
    return f"{mu:.4f} ± {se:.4f}" if key in ("onset", "rho_c") else f"{mu:.3f} ± {se:.3f}"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--before", nargs="+", required=True)
    p.add_argument("--after", nargs="+", required=True)
    p.add_argument("--densities", nargs="+", type=float, default=[0.75, 0.85])
    p.add_argument("--fit-rho-max", type=float, default=None)
    args = p.parse_args()
    before = groups(args.before, args.densities, args.fit_rho_max)
    after = groups(args.after, args.densities, args.fit_rho_max)
    for key in sorted(set(before) & set(after)):
        b, a = before[key], after[key]
        names = [k for k in b[0] if k in a[0]]
        print(f"\n### bed {key[0]}, m = {key[1]:g} ({len(b)} seeds before, {len(a)} after)\n")
        print("| statistic | before | after | difference / combined SEM |")
        print("|---|---|---|---|")
        for name in names:
            mb, sb, _ = path_study.mean_sem([r.get(name, np.nan) for r in b])
            ma, sa, _ = path_study.mean_sem([r.get(name, np.nan) for r in a])
            combined = np.hypot(sb, sa)
            ratio = (ma - mb) / combined if combined > 0 else np.nan
            print(f"| {name} | {cell(mb, sb, name)} | {cell(ma, sa, name)} | {ratio:+.1f} |")


if __name__ == "__main__":
    main()
