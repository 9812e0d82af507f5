"""What the relaxation tolerance alone changes: one punch increment from the same converged state, relaxed to
several tolerances, against the tightest (the same-state protocol of studies/relaxation_methods.md on a campaign
bed).

A compaction with the defaults (L-BFGS, tol 1e-9, 1.6e-2 per step) records its converged states at the
first steps past each density of --states. From each such state (same positions, same punch) one more
increment is taken by each solver of --relaxation at every tolerance of --tols, each from a fresh scene,
collider and solver. Neither FIRE's nor L-BFGS's iterates depend on the tolerance, only where they stop, so
the differences are the solver's own error, free of the path spread that dominates studies/accuracy.md.
Reported per solver and tolerance: iterations and CPU seconds summed over the states, and the largest
relative difference of sigma_up and of the contact number (non-zero contacts per particle, walls included,
by compacta.stats: gamma/(2R) > 5e-5 for pairs, gamma_w/(2R) > 5e-5 for walls) against the same solver's
tightest tolerance that converged.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/same_state_tolerance.py --bed 6k --m 1 10 \\
        [--relaxation fire lbfgs] [--states 0.65 0.70 0.75 0.80 0.85] [--tols 1e-2 1e-4 1e-6 1e-9 1e-11] \\
        [--out studies/accuracy_same_state.md]

--bed takes N:D (R = 220 um, cached ballistic deposition, seed 1) or a preset name (6k, 20k, 40k).
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

import compacta as cp
from compacta.bed import Bed
from compacta.compaction import CompactionSettings, build_scene, collider_engine, punch_steps, relaxation_engine
from compacta.stats.coordination import contacts_per_particle
from machine import commit, cpu

HERE = os.path.dirname(os.path.abspath(__file__))
EPS_TOL = 5e-5  # SPEC 5: a contact is non-zero when gamma/(2R) exceeds this


def contact_number(scene):
    """Non-zero contacts (pairs counted twice, walls once) per particle, as compacta.stats counts them."""
    return contacts_per_particle(np.full(scene.n_particles, scene.bed.radius), scene.pair_contacts(),
                                 scene.wall_contacts(), EPS_TOL)


def reference_states(bed, law, targets):
    """Converged states of a default compaction at the first steps past each target density."""
    scene = build_scene(bed, law, CompactionSettings(rho_max=max(targets) + 1e-9))
    states, pending = [], sorted(targets)
    for _ in punch_steps(scene):
        m = scene.measure()
        if m["density"] >= pending[0] and scene.relaxation["jammed"]:
            states.append((scene.positions.copy(), m["upper_punch_z"], m["density"]))
            while pending and m["density"] >= pending[0]:
                pending.pop(0)
        if not pending:
            break
    return states


def one_increment(bed, law, state, tol, strain, relaxation):
    positions, punch_z, _ = state
    scene = cp.Scene.die(Bed(positions, bed.radius, bed.die_diameter), law, upper_punch_z=punch_z)
    scene.max_step_retries = 0  # the same increment for every tolerance: a failure is reported, not retried
    settings = CompactionSettings(tol=tol, relaxation=relaxation)
    scene.engines = [cp.PunchController(strain_increment=strain, label="punch"), collider_engine(settings),
                     relaxation_engine(settings)]
    start = time.process_time()
    try:
        scene.advance()
    except cp.ConvergenceError as err:
        return {"ok": False, "why": str(err), "cpu": time.process_time() - start}
    return {"ok": True, "cpu": time.process_time() - start, "its": scene.relaxation["iterations"],
            "sigma": scene.measure()["sigma_upper"], "z": contact_number(scene)}


def tolerance_summary(tols, results, count):
    """Per tolerance: sums over the states and the largest errors against the tightest that converged."""
    err_sigma = {t: 0.0 for t in tols}
    err_z = {t: 0.0 for t in tols}
    for k in range(count):
        converged = [t for t in tols if results[t][k]["ok"]]
        if not converged:
            continue
        ref = results[min(converged)][k]
        for t in converged:
            r = results[t][k]
            err_sigma[t] = max(err_sigma[t], abs(r["sigma"] / ref["sigma"] - 1))
            err_z[t] = max(err_z[t], abs(r["z"] - ref["z"]))
    return [{"tol": t, "converged": sum(r["ok"] for r in results[t]),
             "its": sum(r["its"] for r in results[t] if r["ok"]), "cpu": sum(r["cpu"] for r in results[t]),
             "err_sigma": err_sigma[t], "err_z": err_z[t]} for t in tols]


def draw_frontier(summaries, path):
    """Error of sigma_up against CPU time, one line per solver and m (the reference tolerance has no error)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for (m, relaxation), rows in summaries.items():
        pts = [r for r in rows if r["err_sigma"] > 0]
        ax.loglog([r["cpu"] for r in pts], [r["err_sigma"] for r in pts], "o-" if relaxation == "lbfgs" else "s--",
                  label=f"{relaxation}, m = {m:g}")
        for r in pts:
            ax.annotate(f"{r['tol']:.0e}", (r["cpu"], r["err_sigma"]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
    ax.set_xlabel("CPU time of the increments (s)")
    ax.set_ylabel("max relative error of σ_up (–)")
    ax.set_title("one increment from the same states, per tolerance")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bed", default="6k")
    ap.add_argument("--m", nargs="+", type=float, default=[1.0, 10.0])
    ap.add_argument("--relaxation", nargs="+", choices=["fire", "lbfgs"], default=["fire", "lbfgs"])
    ap.add_argument("--states", nargs="+", type=float, default=[0.65, 0.70, 0.75, 0.80, 0.85])
    ap.add_argument("--tols", nargs="+", type=float, default=[1e-2, 1e-4, 1e-6, 1e-9, 1e-11])
    ap.add_argument("--strain", type=float, default=CompactionSettings().strain_increment)
    ap.add_argument("--out", default=os.path.join(HERE, "..", "studies", "accuracy_same_state.md"))
    args = ap.parse_args()
    bed = cp.presets.bed_from_spec(args.bed, seed=1)
    tols = sorted(args.tols, reverse=True)
    command = ("PYTHONPATH=build/python:py /usr/bin/python3 bench/same_state_tolerance.py --bed " + args.bed +
               " --m " + " ".join(f"{m:g}" for m in args.m) + " --relaxation " + " ".join(args.relaxation) +
               " --states " + " ".join(f"{s:g}" for s in args.states) +
               " --tols " + " ".join(f"{t:g}" for t in tols) + f" --strain {args.strain:g}")
    figure = os.path.splitext(args.out)[0] + ".png"
    lines = ["# What the tolerance alone changes: one increment from the same state", "",
             f"Generated by `bench/same_state_tolerance.py` on {time.strftime('%Y-%m-%d')} at {commit()} "
             f"({cpu()}):", "",
             "    " + command, "",
             f"Bed {args.bed}: {bed.n} spheres, D = {bed.die_diameter * 1e3:g} mm, R = {bed.radius * 1e6:g} µm; "
             f"Storåkers κ = 245 GPa. From the converged states of a default compaction (L-BFGS, tol 1e-9, "
             f"{args.strain:g} per step) at the first jammed steps past ρ = " +
             ", ".join(f"{s:g}" for s in args.states) +
             f", one increment of {args.strain:g} relaxed by each solver at each tolerance (fresh scene, collider "
             "and solver; a solver's iterates do not depend on the tolerance, only where it stops). Errors are "
             "against the same solver's tightest tolerance that converged from the same state; Z is the number "
             "of non-zero contacts (γ/(2R) > 5e-5) per particle, walls included. Iterations: FIRE steps or "
             "L-BFGS iterations.", "",
             f"![error against cost]({os.path.basename(figure)})", "",
             "| m | solver | tol | increments converged | iterations (sum) | CPU [s] (sum) | max rel. error σ_up | "
             "max error Z |",
             "|---|---|---|---|---|---|---|---|"]
    summaries = {}
    for m in args.m:
        law = cp.StorakersPlastic(kappa=245e9, m=m)
        states = reference_states(bed, law, args.states)
        for relaxation in args.relaxation:
            results = {t: [one_increment(bed, law, s, t, args.strain, relaxation) for s in states] for t in tols}
            for t in tols:
                print(m, relaxation, t, [(r["its"], r["sigma"]) if r["ok"] else r["why"] for r in results[t]],
                      flush=True)
            summaries[(m, relaxation)] = rows = tolerance_summary(tols, results, len(states))
            lines += [f"| {m:g} | {relaxation} | {r['tol']:g} | {r['converged']} of {len(states)} | {r['its']} | "
                      f"{r['cpu']:.1f} | {r['err_sigma']:.2e} | {r['err_z']:.2e} |" for r in rows]
        lines.append(f"| {m:g} | (states at ρ = {', '.join(f'{s[2]:.4f}' for s in states)}) | | | | | | |")
    draw_frontier(summaries, figure)
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
