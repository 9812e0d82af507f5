"""Per-step profile of one compaction: where each static solve spends its time.

One line per punch step: density, Newton iterations, FIRE steps, factorizations, and the solve time split
into force/Hessian assembly, CHOLMOD factorization, linear solves and collider rebuilds, then the run's
total CPU time. The measurements in studies/performance.md that compare solver settings come from it, e.g.

    PYTHONPATH=build/python:py OPENBLAS_NUM_THREADS=1 /usr/bin/python3 bench/step_profile.py \
        --bed 1000:5.4e-3 --m 1 --rho 0.80 --relaxation fire --neighbours grid

--bed takes N:D (R = 220 um, cached ballistic deposition, seed 1) or a preset name (6k, 20k, 40k).
"""
from __future__ import annotations

import argparse
import time

import compacta as cp
from compacta.compaction import punch_steps


def engines(args):
    kw = dict(tol=args.tol, force_threshold=args.force_threshold, label="relax")
    collider = cp.NeighbourCollider(skin=args.skin * 220e-6, search=args.neighbours,
                                               label="collider")
    if args.relaxation == "fire":
        relax = cp.FireRelaxation(dt_max_factor=args.dt_max_factor, **kw)
    else:
        relax = cp.NewtonRelaxation(fire_after=args.fire_after, **kw)
    return [cp.PunchController(strain_increment=args.strain, until=cp.density(args.rho), label="punch"), collider, relax]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bed", default="1000:5.4e-3")
    ap.add_argument("--m", type=float, default=1.0, help="Storakers hardening exponent (kappa = 245 GPa)")
    ap.add_argument("--rho", type=float, default=0.80)
    ap.add_argument("--strain", type=float, default=1.6e-2)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--force-threshold", type=float, default=1e-9,
                    help="gamma/(2R) above which a contact counts as carrying force (unjammed criterion)")
    ap.add_argument("--relaxation", choices=["fire", "newton"], default="fire")
    ap.add_argument("--fire-after", type=int, default=20, help="Newton: iterations before FIRE takes over")
    ap.add_argument("--dt-max-factor", type=float, default=13.5, help="FIRE: dt_max over dt0")
    ap.add_argument("--neighbours", choices=["grid", "triangulation"], default="grid")
    ap.add_argument("--skin", type=float, default=0.0, help="collider skin over R (0: the default, 0.3)")
    ap.add_argument("--cpu-limit", type=float, default=1e9, help="stop after this much CPU time [s]")
    args = ap.parse_args()

    bed = cp.presets.bed_from_spec(args.bed, seed=1)
    scene = cp.Scene.die(bed, cp.StorakersPlastic(kappa=245e9, m=args.m))
    scene.engines = engines(args)
    print(f"{'step':>4} {'rho':>6} {'newton':>6} {'fire':>7} {'factor#':>7} {'solve[s]':>8} {'assembly':>8} "
          f"{'factor':>7} {'linear':>7} {'collider':>8} {'rebuilds':>8} {'residual':>9} {'cpu[s]':>7}")
    start = time.process_time()
    newton_total = fire_total = 0
    for _ in punch_steps(scene):
        r = scene.relaxation
        newton, fire = (0, r["iterations"]) if args.relaxation == "fire" else (r["iterations"], r["fire_iterations"])
        newton_total += newton
        fire_total += fire
        print(f"{scene.step:4d} {scene.measure()['density']:6.4f} {newton:6d} {fire:7d} {r['linear_solves']:7d} "
              f"{r['seconds']:8.2f} {r['assembly_seconds']:8.2f} {r['factor_seconds']:7.2f} "
              f"{r['linear_solve_seconds']:7.2f} {r['collider_seconds']:8.2f} {r['collider_rebuilds']:8d} "
              f"{r['residual']:9.1e} {time.process_time() - start:7.1f}", flush=True)
        if time.process_time() - start >= args.cpu_limit:
            break
    print(f"total: {scene.step} steps to rho = {scene.measure()['density']:.4f}, {newton_total} Newton iterations, "
          f"{fire_total} FIRE steps, {time.process_time() - start:.1f} s CPU, "
          f"sigma_up = {scene.measure()['sigma_upper']:.4e} Pa")


if __name__ == "__main__":
    main()
