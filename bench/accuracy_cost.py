"""What accuracy costs in time: sweep the relaxation tolerance and the punch increment, compare every run
with the tightest one, and write studies/accuracy.md plus studies/accuracy_frontier.png.

For each setting a compaction of the same cached ballistic bed is recorded and analysed with
compacta.stats; its error against the reference run (per m: the smallest increment, then the tightest
tolerance, then the first solver of --relaxation, among the runs that finished) is
- sigma: the largest relative difference of sigma_up(rho), interpolated at the reference's densities in the
  loaded range rho_c + 0.05 .. rho_max;
- Z: the largest absolute difference of the bulk coordination Z(rho) over the same densities;
- rho_c, theta, beta: differences of the fitted values; alpha_pp: relative difference of the particle-particle
  force-distribution alpha at the final state (all runs end exactly at rho_max).

    PYTHONPATH=build/python:py /usr/bin/python3 bench/accuracy_cost.py --n 300 --diameter 3.5e-3 --m 1 10
    PYTHONPATH=build/python:py /usr/bin/python3 bench/accuracy_cost.py --preset 6k --name 6k --m 1 ...

Each run builds the engine list `compacta compact` builds (compacta.compaction.build_scene), with each
solver named by --relaxation (several give one frontier line per solver). --name writes
doc/accuracy_<name>.md and doc/accuracy_<name>_frontier.png instead of studies/accuracy.md (whose reading of
the 300-sphere sweep is kept by hand below its table). --results FILE keeps every finished run (cost and
curves, one JSON line each) and reuses it when the same bed, solver, m, increment and tolerance come again:
a killed sweep resumes, and sweeps run in separate processes (one per m, say) can be written up as one.
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np

import compacta as cp
from compacta import analysis
from compacta.compaction import CompactionSettings, SolverWork, build_scene, punch_steps
from compacta.stats.curves import interpolate_curve
from machine import commit

HERE = os.path.dirname(os.path.abspath(__file__))
DOC_DIR = os.path.join(HERE, "..", "studies")


def compact(bed, m, strain, tol, rho_max, path, max_iterations, relaxation):
    # Newton's budget is its own (iterations of ~1 000 per step are normal for it); FIRE and L-BFGS keep their
    # automatic ones.
    settings = CompactionSettings(strain_increment=strain, rho_max=rho_max, tol=tol, relaxation=relaxation,
                                  max_iterations=max_iterations if relaxation == "newton" else None)
    scene = build_scene(bed, cp.StorakersPlastic(kappa=245e9, m=m), settings, out=path)
    cpu, work = time.process_time(), SolverWork()
    status, why = "ok", ""
    try:
        for _ in punch_steps(scene):
            work.add(scene.relaxation)
    except cp.ConvergenceError as err:
        status, why = f"failed at step {err.step} (residual {err.residual:.1e})", str(err)
    scene.engines = []  # closes the recorder's file before analysis
    return {"cpu": time.process_time() - cpu, "iterations": work.solver_iterations,
            "evaluations": work.totals["energy_evaluations"], "status": status, "error": why, "steps": scene.step}


def summary(path):
    result = analysis.analyze(path).json
    steps = result["steps"]
    out = {"rho": np.array(steps["rho"], float), "sigma": np.array(steps["sigma_upper"], float),
           "Z": np.array(steps["Z"], float)}
    for key in ("rho_c", "theta"):
        out[key] = (result["jamming"].get(key) or {}).get("value", np.nan)
    out["beta"] = (result["pressure"].get("beta") or {}).get("value", np.nan)
    final = result["forces"]["states"][-1] if result["forces"]["states"] else {}
    out["alpha_pp"] = ((final.get("pp") or {}).get("alpha") or {}).get("value", np.nan)
    return out


def _curve(run, key, grid):
    return interpolate_curve(run["rho"], run[key], grid, outside="clamp")


def errors(run, ref):
    # Compare where the reference carries load clearly: from rho_c + 0.05 (the first few loaded states sit at
    # pressures orders of magnitude below the final one, where a relative error says little).
    lo = ref["rho_c"] + 0.05 if np.isfinite(ref["rho_c"]) else ref["rho"].min()
    grid = ref["rho"][(ref["rho"] >= lo) & (ref["sigma"] > 0)]
    sig, z = _curve(run, "sigma", grid), _curve(run, "Z", grid)
    ref_sig, ref_z = _curve(ref, "sigma", grid), _curve(ref, "Z", grid)
    return {"sigma": float(np.nanmax(np.abs(sig / ref_sig - 1))) if grid.size else np.nan,
            "Z": float(np.nanmax(np.abs(z - ref_z))) if grid.size else np.nan,
            "rho_c": abs(run["rho_c"] - ref["rho_c"]), "theta": abs(run["theta"] - ref["theta"]),
            "beta": abs(run["beta"] - ref["beta"]),
            "alpha_pp": abs(run["alpha_pp"] / ref["alpha_pp"] - 1)}


class ResultStore:
    """Finished runs (cost and curves) in a JSON-lines file, keyed by bed, solver, m, increment and tolerance."""

    def __init__(self, path, bed):
        self.path, self.bed, self.runs = path, bed, {}
        self.bed_key = f"{bed.n}:{bed.die_diameter:g}:{bed.seed}"
        if path and os.path.exists(path):
            with open(path) as fh:
                for number, line in enumerate(fh, 1):
                    try:
                        entry = json.loads(line)
                        key = tuple(entry["key"])
                    except (ValueError, KeyError, TypeError) as err:
                        raise SystemExit(f"{path}:{number}: not a result line of accuracy_cost.py ({err})")
                    self.runs[key] = (entry["cost"], _arrays(entry["summary"]))

    def run(self, relaxation, m, strain, tol, rho_max, max_iterations, scratch_dir):
        """(cost, summary) of this setting on the store's bed: the stored run, else a new compaction (recorded in
        scratch_dir, analysed, stored). The summary is None when the run failed."""
        key = (self.bed_key, relaxation, float(m), float(strain), float(tol))
        if key in self.runs:
            return self.runs[key]
        path = os.path.join(scratch_dir, f"{relaxation}_seed{self.bed.seed}_m{m:g}_s{strain:g}_t{tol:g}.h5")
        cost = compact(self.bed, m, strain, tol, rho_max, path, max_iterations, relaxation)
        summ = summary(path) if cost["status"] == "ok" else None
        self.runs[key] = (cost, summ)
        if self.path:
            plain = None if summ is None else {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                                               for k, v in summ.items()}
            with open(self.path, "a") as fh:
                fh.write(json.dumps({"key": list(key), "cost": cost, "summary": plain}) + "\n")
        return cost, summ


def _arrays(summ):
    return None if summ is None else {k: (np.array(v, float) if isinstance(v, list) else float(v))
                                      for k, v in summ.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", choices=sorted(cp.presets.PRESETS), help="a campaign bed instead of --n/--diameter")
    ap.add_argument("--name", default="", help="write doc/accuracy_<name>.md and its figure")
    ap.add_argument("--relaxation", nargs="+", choices=["lbfgs", "fire", "newton"], default=["lbfgs"])
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--diameter", type=float, default=3.5e-3)
    ap.add_argument("--m", nargs="+", type=float, default=[1.0, 10.0])
    ap.add_argument("--rho-max", type=float, default=0.85)
    ap.add_argument("--tols", nargs="+", type=float, default=[1e-2, 1e-4, 1e-6, 1e-9, 1e-11])
    ap.add_argument("--strains", nargs="+", type=float, default=[3.2e-2, 1.6e-2, 8e-3, 4e-3, 2e-3])
    ap.add_argument("--base-strain", type=float, default=1.6e-2, help="increment of the tolerance sweep")
    ap.add_argument("--base-tol", type=float, default=1e-9, help="tolerance of the increment sweep")
    ap.add_argument("--max-iterations", type=int, default=3000, help="Newton iterations per step")
    ap.add_argument("--results", default="", help="JSON-lines file of finished runs, read and appended")
    args = ap.parse_args()
    bed = (cp.presets.bed(args.preset, seed=1) if args.preset else
           cp.presets.cached_deposit(args.n, args.diameter, 220e-6, seed=1))
    store = ResultStore(args.results, bed)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for m in args.m:
            settings = [(min(args.strains), min(args.tols))] + [(args.base_strain, t) for t in args.tols] + \
                       [(s, args.base_tol) for s in args.strains]
            settings = [(r, s, t) for r in args.relaxation for s, t in dict.fromkeys(settings)]
            results = {}
            for relaxation, strain, tol in settings:
                found = store.run(relaxation, m, strain, tol, args.rho_max, args.max_iterations, tmp)
                results[(relaxation, strain, tol)] = found
                print(relaxation, m, strain, tol, found[0], flush=True)
            # Reference: the smallest increment, then the tightest tolerance, then the first solver named.
            order = {r: i for i, r in enumerate(args.relaxation)}
            finished = sorted((k for k, (c, s_) in results.items() if s_ is not None),
                              key=lambda k: (k[1], k[2], order[k[0]]))
            ref_key = finished[0] if finished else None
            ref = results[ref_key][1] if ref_key else None
            for (relaxation, strain, tol), (cost, summ) in results.items():
                err = errors(summ, ref) if (summ is not None and ref is not None) else {}
                rows.append(dict(relaxation=relaxation, m=m, strain=strain, tol=tol,
                                 reference=(relaxation, strain, tol) == ref_key,
                                 **cost, **{f"err_{k}": v for k, v in err.items()}))
    write_doc(rows, args, bed)


def write_doc(rows, args, bed):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, sweep in zip(axes, ("tolerance", "increment")):
        for relaxation, m in ((r, m) for r in args.relaxation for m in args.m):
            pts = [r for r in rows if r["m"] == m and r["relaxation"] == relaxation and not r["reference"] and
                   "err_sigma" in r and
                   (r["strain"] == args.base_strain if sweep == "tolerance" else r["tol"] == args.base_tol)]
            pts.sort(key=lambda r: r["cpu"])
            label = f"{relaxation}, m = {m:g}" if len(args.relaxation) > 1 else f"m = {m:g}"
            ax.loglog([r["cpu"] for r in pts], [max(r["err_sigma"], 1e-12) for r in pts],
                      "o-" if relaxation == args.relaxation[0] else "s--", label=label)
            for r in pts:
                ax.annotate(f"{r['tol']:.0e}" if sweep == "tolerance" else f"{r['strain']:.1e}",
                            (r["cpu"], max(r["err_sigma"], 1e-12)), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        ax.set_xlabel("CPU time of the compaction (s)")
        ax.set_ylabel("max relative error of σ_up(ρ) (–)")
        ax.set_title(f"{sweep} sweep" + (f" (strain {args.base_strain:g})" if sweep == "tolerance"
                                         else f" (tol {args.base_tol:g})"))
        ax.grid(True, which="both", alpha=0.3)
        # Under a decade of data a log axis has no major tick and labels its minor ones on top of each other.
        xs = [v for line in ax.get_lines() for v in line.get_xdata()]
        ys = [v for line in ax.get_lines() for v in line.get_ydata()]
        if xs and max(xs) < 10 * min(xs):
            ax.set_xscale("linear")
        if ys and max(ys) < 10 * min(ys):
            ax.set_yscale("linear")
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    stem = f"accuracy_{args.name}" if args.name else "accuracy"
    figure = f"{stem}_frontier.png"
    fig.savefig(os.path.join(DOC_DIR, figure), dpi=110)
    lines = ["# What accuracy costs in time", "",
             f"Bed: {bed.n} spheres, ballistic (seed 1), D = {bed.die_diameter * 1e3:g} mm, R = 220 µm; Storåkers "
             f"κ = 245 GPa; compaction to ρ = {args.rho_max}. Reference per m: the smallest increment and the "
             "tightest tolerance among the runs that finished (marked ref). Measured "
             f"{time.strftime('%Y-%m-%d')} at {commit()} by", "",
             "    PYTHONPATH=build/python:py /usr/bin/python3 bench/accuracy_cost.py " +
             " ".join(f"--{k.replace('_', '-')} {' '.join(map(str, v)) if isinstance(v, list) else v}"
                      for k, v in vars(args).items()
                      if v not in ("", None) and not (args.preset and k in ("n", "diameter"))), "",
             f"![accuracy-cost frontier]({figure})", "",
             f"Solvers: {', '.join(args.relaxation)}. 'solver its' counts Newton iterations plus FIRE steps, or "
             "L-BFGS iterations; 'evaluations' counts energy evaluations, line searches included.", "",
             "| solver | m | strain/step | tol | status | steps | CPU [s] | solver its | evaluations | err σ (rel) | "
             "err Z̄ | err ρ_c | err θ | err β | err α_pp (rel) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    def g(r, k):
        return f"{r[k]:.2e}" if k in r and np.isfinite(r[k]) else "–"
    for r in rows:
        tag = " (ref)" if r["reference"] else ""
        lines.append(f"| {r['relaxation']} | {r['m']:g} | {r['strain']:g}{tag} | {r['tol']:g} | {r['status']} | "
                     f"{r['steps']} | {r['cpu']:.1f} | "
                     f"{r['iterations']} | {r.get('evaluations', '–')} | {g(r, 'err_sigma')} | {g(r, 'err_Z')} | "
                     f"{g(r, 'err_rho_c')} | {g(r, 'err_theta')} | {g(r, 'err_beta')} | {g(r, 'err_alpha_pp')} |")
    failures = [r for r in rows if r.get("error")]
    if failures:
        lines += ["", "Failed runs (the solver's message):", ""]
        lines += [f"- {r['relaxation']}, m = {r['m']:g}, {r['strain']:g} per step, tol {r['tol']:g}: {r['error']}"
                  for r in failures]
    with open(os.path.join(DOC_DIR, f"{stem}.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
