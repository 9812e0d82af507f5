"""The seed-to-seed spread of a compaction against the differences between settings.

One compaction's sigma_up(rho) carries the spread of the minima its path passed through (studies/accuracy.md),
so whether a setting is "within 1 % of the reference" can only be judged against that spread. This script
compacts the same bed deposited with several seeds, at each increment of --strains (the first is the
reference), and reports at the densities of --densities:
- the reference's ensemble: mean sigma_up, the seed-to-seed spread (standard deviation over the mean), mean
  Z and its spread;
- every other setting against it, seed by seed (same deposited bed): the mean relative difference of
  sigma_up and its standard error over the seeds, and the same for Z (absolute);
- the fitted rho_c and beta per setting (mean and spread over the seeds).

    PYTHONPATH=build/python:py /usr/bin/python3 bench/seed_ensemble.py --bed 6k --seeds 1 2 3 4 --m 1 \\
        --strains 8e-3 1.6e-2 3.2e-2 [--tol 1e-9] [--relaxation lbfgs] [--results bench/out/seeds.jsonl]

Each run is the engine list `compacta compact` builds (bench/accuracy_cost.py's compact); --results keeps
the finished runs, so a killed ensemble resumes. Writes studies/accuracy_seeds.md (or --out).
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

import compacta as cp
from compacta.stats.curves import interpolate_curve
from accuracy_cost import ResultStore
from machine import commit, cpu

HERE = os.path.dirname(os.path.abspath(__file__))


def at(run, key, densities):
    """The run's curve at the densities; nan outside the range it covered (its last state is rho_max up to the
    punch's rounding, so a density within 1e-4 of it counts as that state)."""
    return interpolate_curve(run["rho"], run[key], densities, outside="nan", snap=1e-4)


def mean_and_error(values):
    """Mean over the seeds and its standard error (nan with fewer than two)."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return np.nan, np.nan
    return values.mean(), (values.std(ddof=1) / np.sqrt(values.size) if values.size > 1 else np.nan)


def spread(values):
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return values.std(ddof=1) if values.size > 1 else np.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bed", default="6k", help="a preset (6k, 20k, 40k) or N:D (R = 220 um)")
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3, 4])
    ap.add_argument("--m", nargs="+", type=float, default=[1.0])
    ap.add_argument("--strains", nargs="+", type=float, default=[8e-3, 1.6e-2, 3.2e-2],
                    help="punch increments; the first is the reference")
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--relaxation", choices=["lbfgs", "fire", "newton"], default="lbfgs")
    ap.add_argument("--rho-max", type=float, default=0.85)
    ap.add_argument("--densities", nargs="+", type=float, default=[0.70, 0.75, 0.80, 0.85])
    ap.add_argument("--max-iterations", type=int, default=3000, help="Newton iterations per step")
    ap.add_argument("--results", default="", help="JSON-lines file of finished runs, read and appended")
    ap.add_argument("--out", default=os.path.join(HERE, "..", "studies", "accuracy_seeds.md"))
    args = ap.parse_args()
    if len(args.seeds) < 2:
        raise SystemExit("--seeds: a spread needs at least two seeds")
    densities = np.array(sorted(args.densities))
    runs = {}  # (m, strain, seed) -> summary, or None when the run failed
    costs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            bed = cp.presets.bed_from_spec(args.bed, seed=seed)
            store = ResultStore(args.results, bed)
            for m in args.m:
                for strain in args.strains:
                    found = store.run(args.relaxation, m, strain, args.tol, args.rho_max, args.max_iterations, tmp)
                    costs[(m, strain, seed)], runs[(m, strain, seed)] = found
                    print(seed, m, strain, found[0], flush=True)
    write_doc(args, densities, runs, costs)


def write_doc(args, densities, runs, costs):
    ref_strain, others = args.strains[0], args.strains[1:]
    command = ("PYTHONPATH=build/python:py /usr/bin/python3 bench/seed_ensemble.py --bed " + args.bed +
               " --seeds " + " ".join(map(str, args.seeds)) + " --m " + " ".join(f"{m:g}" for m in args.m) +
               " --strains " + " ".join(f"{s:g}" for s in args.strains) + f" --tol {args.tol:g} --relaxation "
               f"{args.relaxation} --rho-max {args.rho_max:g} --densities " +
               " ".join(f"{d:g}" for d in densities))
    lines = ["# The seed-to-seed spread against the differences between settings", "",
             f"Generated by `bench/seed_ensemble.py` on {time.strftime('%Y-%m-%d')} at {commit()} ({cpu()}):", "",
             "    " + command, "",
             f"Bed {args.bed} deposited with seeds {', '.join(map(str, args.seeds))}; Storåkers κ = 245 GPa; "
             f"{args.relaxation}, tol {args.tol:g}, compacted to ρ = {args.rho_max:g}. Reference: {ref_strain:g} "
             "per step. Spread: standard deviation over the seeds (relative to the mean for σ_up). Differences: "
             "seed by seed against the reference on the same bed, mean ± standard error over the seeds (σ_up "
             "relative, Z absolute). Z: the bulk coordination of compacta.stats.", ""]
    for m in args.m:
        ok_seeds = [s for s in args.seeds if all(runs[(m, st, s)] is not None for st in args.strains)]
        failed = [s for s in args.seeds if s not in ok_seeds]
        lines += [f"## m = {m:g}", ""]
        if failed:
            lines += [f"Seeds left out (a run failed): {', '.join(map(str, failed))}.", ""]
        if len(ok_seeds) < 2:
            lines += ["Fewer than two seeds finished every setting: no spread.", ""]
            continue
        ref = {s: runs[(m, ref_strain, s)] for s in ok_seeds}
        sig_ref = np.array([at(ref[s], "sigma", densities) for s in ok_seeds])
        z_ref = np.array([at(ref[s], "Z", densities) for s in ok_seeds])
        header = "| ρ | σ_up mean [Pa] | σ_up spread | Z mean | Z spread |"
        for st in others:
            header += f" Δσ_up, {st:g} | ΔZ, {st:g} |"
        lines += [header, "|" + "---|" * (5 + 2 * len(others))]
        for j, rho in enumerate(densities):
            sig_mean = np.nanmean(sig_ref[:, j])
            row = (f"| {rho:.2f} | {sig_mean:.3e} | {spread(sig_ref[:, j]) / sig_mean:.1%} | "
                   f"{np.nanmean(z_ref[:, j]):.3f} | {spread(z_ref[:, j]):.3f} |")
            for st in others:
                sig = np.array([at(runs[(m, st, s)], "sigma", densities)[j] for s in ok_seeds])
                z = np.array([at(runs[(m, st, s)], "Z", densities)[j] for s in ok_seeds])
                ds, es = mean_and_error(sig / sig_ref[:, j] - 1)
                dz, ez = mean_and_error(z - z_ref[:, j])
                row += f" {ds:+.1%} ± {es:.1%} | {dz:+.3f} ± {ez:.3f} |"
            lines.append(row)
        lines += ["", "| strain/step | CPU [s] (mean) | solver its (mean) | ρ_c mean | ρ_c spread | β mean | "
                  "β spread |",
                  "|---|---|---|---|---|---|---|"]
        for st in args.strains:
            fits = [runs[(m, st, s)] for s in ok_seeds]
            rho_c = [f["rho_c"] for f in fits]
            beta = [f["beta"] for f in fits]
            cpu_mean = np.mean([costs[(m, st, s)]["cpu"] for s in ok_seeds])
            its_mean = np.mean([costs[(m, st, s)]["iterations"] for s in ok_seeds])
            lines.append(f"| {st:g}{' (ref)' if st == ref_strain else ''} | {cpu_mean:.1f} | {its_mean:.0f} | "
                         f"{np.nanmean(rho_c):.4f} | {spread(rho_c):.4f} | {np.nanmean(beta):.3f} | "
                         f"{spread(beta):.3f} |")
        lines.append("")
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
