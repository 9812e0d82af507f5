"""YADE side of bench/vs_yade.py: compact a given bed in a die with YADE (run under `yade`, not python3).

    yade -j1 -n -x bench/yade_die.py --bed bench/out/bed_2000.json --out bench/out/yade_2000.json \
        --velocity 0.05 [--walls matched|native] [--segments 96] [--relax-at 0.70 0.85] ...

bench/vs_yade.py writes the bed file and runs this script; it is not part of compacta and imports nothing
from it. The bed file is JSON: {"n", "radius", "die_diameter", "positions": [[x, y, z], ...], "digest"};
die axis x = y = 0, floor z = 0 (compacta's convention). Every sphere is created with utils.sphere at the
given centre: YADE deposits nothing.

Scene (the YADE setup researchers use for this die, studies/vs_yade.md): frictionless Hertz spheres (FrictMat
E, nu, friction 0, density 2500), Ip2_FrictMat_FrictMat_MindlinPhys + Law2_ScGeom_MindlinPhys_Mindlin, no viscous
damping, die wall from geom.facetCylinder (flat facets at D/2, i.e. vertices at (D/2)/cos(pi/segments)), punches as
utils.wall on z, NewtonIntegrator with Cundall damping, no gravity, dt = dt_factor * PWaveTimeStep(). The
upper punch moves down at constant velocity from the bed top; the lower punch is fixed at z = 0.

Walls (--walls):
  native   the walls are made of the spheres' own material. YADE's utils.wall contact then uses R* = R/2 and
           E* = E/(2(1 - nu^2)) (a wall contact at overlap d carries the force of a sphere pair at d), and
           its facet contact uses R* = 2R/3: 2.83x (punches) and 2.45x (die) softer than compacta's mirror
           convention (a pair at 2d, the rigid-flat Hertz solution).
  matched  (default) the walls get Young's modulus E and a Poisson ratio chosen so that the Mindlin law's
           E* sqrt(R*) equals E sqrt(R) / (1 - nu^2), i.e. exactly compacta's mirror convention (rigid flat):
           1 - nu_w^2 = (1 - nu^2)(sqrt(R*/R) - 1), so nu_w = 1.1254 for the punches (R* = R/2) and 1.0803
           for the die facets (R* = 2R/3) at nu = 0.3 (wall_poisson()). A Poisson ratio > 1 is unphysical
           but only enters E* here: friction is zero, so the shear stiffness it also changes carries no force.
           Checked by --check-walls (one sphere on each kind of wall at a fixed overlap).

Recorded at each --states density (rho = N (4/3) pi R^3 / (pi R_D^2 H), H the punch gap), reached by running
exactly the number of steps that brings the punch there: sigma_up, sigma_low (axial force on each punch over
pi R_D^2), the die's radial force, unbalancedForce() (mean |net force| over the spheres / mean interaction
force) and unbalancedForce(True) (the same with the max), the mean interaction force, the number of
interactions, wall and CPU time of the compaction so far. At each --relax-at density the punch is stopped
and the bed relaxed until unbalancedForce() < --relax-tol or --relax-seconds have passed; states before the
last are relaxed on a copy (O.saveTmp / O.loadTmp), so the compaction path and its clock are unchanged.
The JSON output is rewritten after every state, so a run stopped early keeps what it reached.
"""
import argparse
import json
import math
import os
import sys
import time

from yade import O, geom, utils  # noqa: F401  (O is also a builtin under yade)
from yade.wrapper import (FrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, Bo1_Facet_Aabb,
                          Bo1_Wall_Aabb, InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ig2_Facet_Sphere_ScGeom,
                          Ig2_Wall_Sphere_ScGeom, Ip2_FrictMat_FrictMat_MindlinPhys,
                          Law2_ScGeom_MindlinPhys_Mindlin, NewtonIntegrator)


def wall_poisson(nu, r_star_over_r):
    """Poisson ratio of a wall material (same E as the spheres) that makes YADE's Mindlin contact, whose
    equivalent radius is r_star_over_r * R, as stiff as compacta's mirror convention, F = (4/3) E/(1-nu^2)
    sqrt(R) d^(3/2): E* = E/(1-nu^2) / sqrt(r_star_over_r), and 1/E* = (1-nu^2)/E + (1-nu_w^2)/E."""
    one_minus = (1.0 - nu ** 2) * (math.sqrt(r_star_over_r) - 1.0)
    return math.sqrt(1.0 - one_minus)


def parse(argv):
    ap = argparse.ArgumentParser(prog="yade_die.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bed", help="bed JSON written by bench/vs_yade.py")
    ap.add_argument("--out", help="result JSON")
    ap.add_argument("--E", type=float, default=10e9)
    ap.add_argument("--nu", type=float, default=0.3)
    ap.add_argument("--density", type=float, default=2500.0, help="material density [kg/m^3]")
    ap.add_argument("--damping", type=float, default=0.7, help="NewtonIntegrator Cundall damping")
    ap.add_argument("--dt-factor", type=float, default=0.8, help="dt = factor * PWaveTimeStep()")
    ap.add_argument("--segments", type=int, default=96, help="facets of the die (geom.facetCylinder)")
    ap.add_argument("--walls", choices=["matched", "native"], default="matched")
    ap.add_argument("--velocity", type=float, default=0.05, help="upper punch speed [m/s]")
    ap.add_argument("--rho-final", type=float, default=0.85)
    ap.add_argument("--states", type=float, nargs="+",
                    default=[0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.85], help="densities to record")
    ap.add_argument("--relax-at", type=float, nargs="*", default=[0.70, 0.85])
    ap.add_argument("--relax-tol", type=float, default=1e-4)
    ap.add_argument("--relax-seconds", type=float, default=120.0, help="wall-time cap of one relaxation")
    ap.add_argument("--relax-chunk", type=int, default=200, help="steps between unbalancedForce() checks")
    ap.add_argument("--max-seconds", type=float, default=1e9, help="stop the compaction after this wall time")
    ap.add_argument("--check-walls", action="store_true", help="only check the wall conventions and exit")
    return ap.parse_args(argv)


def materials(args):
    sphere = O.materials.append(FrictMat(young=args.E, poisson=args.nu, frictionAngle=0.0, density=args.density,
                                         label="spheres"))
    if args.walls == "native":
        return sphere, sphere, sphere
    punch = O.materials.append(FrictMat(young=args.E, poisson=wall_poisson(args.nu, 0.5), frictionAngle=0.0,
                                        density=args.density, label="punch"))
    die = O.materials.append(FrictMat(young=args.E, poisson=wall_poisson(args.nu, 2.0 / 3.0), frictionAngle=0.0,
                                      density=args.density, label="die"))
    return sphere, punch, die


def engines(damping):
    return [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb(), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_MindlinPhys()],
                        [Law2_ScGeom_MindlinPhys_Mindlin()]),
        NewtonIntegrator(damping=damping, gravity=(0, 0, 0)),
    ]


def check_walls(args):
    """One sphere pressed by d = 1e-3 R on a punch and on a die facet, and a pair at d: force ratios."""
    R = 220e-6
    sm, pm, dm = materials(args)
    d = 1e-3 * R
    a = O.bodies.append(utils.sphere((0, 0, 1e-2), R, material=sm, fixed=True))
    b = O.bodies.append(utils.sphere((0, 0, 1e-2 + 2 * R - d), R, material=sm, fixed=True))
    w = O.bodies.append(utils.wall(0, axis=2, sense=1, material=pm))
    c = O.bodies.append(utils.sphere((0.02, 0, R - d), R, material=sm, fixed=True))
    f = O.bodies.append(utils.facet([(0.05, -0.01, -0.01), (0.05, 0.01, -0.01), (0.05, 0.0, 0.02)], material=dm,
                                    fixed=True))
    e = O.bodies.append(utils.sphere((0.05 - R + d, 0, 0), R, material=sm, fixed=True))
    O.engines = engines(args.damping)
    O.dt = 1e-9
    O.run(1, True)
    n_h = args.E * math.sqrt(2 * R) / (3 * (1 - args.nu ** 2))
    out = {"walls": args.walls, "pair_at_d": n_h * d ** 1.5, "mirror_at_2d": n_h * (2 * d) ** 1.5}
    for name, (i, j) in dict(pair=(a, b), punch=(w, c), die_facet=(f, e)).items():
        out[name] = O.interactions[i, j].phys.normalForce.norm()
    out["punch_over_mirror"] = out["punch"] / out["mirror_at_2d"]
    out["die_over_mirror"] = out["die_facet"] / out["mirror_at_2d"]
    out["pair_over_pair_law"] = out["pair"] / out["pair_at_d"]
    print(json.dumps(out), flush=True)
    return out


def write(path, data):
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(data, fh, indent=1)
    os.replace(tmp, path)


def main(argv):
    args = parse(argv)
    if args.check_walls:
        check_walls(args)
        return 0
    if not args.bed or not args.out:
        print("yade_die.py: --bed and --out are required", file=sys.stderr)
        return 2
    with open(args.bed) as fh:
        bed = json.load(fh)
    n, R, D = int(bed["n"]), float(bed["radius"]), float(bed["die_diameter"])
    rd = D / 2
    area = math.pi * rd ** 2
    solid = n * 4.0 / 3.0 * math.pi * R ** 3
    positions = bed["positions"]
    top = max(p[2] for p in positions) + R

    sm, pm, dm = materials(args)
    for p in positions:
        O.bodies.append(utils.sphere(tuple(p), R, material=sm))
    low = O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=pm))
    up = O.bodies.append(utils.wall(top, axis=2, sense=-1, material=pm))
    # facets at distance rd from the axis: vertices on the circumscribed circle
    height = top + 4 * R
    die_ids = O.bodies.append(geom.facetCylinder((0, 0, height / 2 - 2 * R), rd / math.cos(math.pi / args.segments),
                                                 height, segmentsNumber=args.segments, wallMask=4, material=dm,
                                                 fixed=True))
    O.engines = engines(args.damping)
    O.dt = args.dt_factor * utils.PWaveTimeStep()
    dt = O.dt

    def gap():
        return O.bodies[up].state.pos[2] - O.bodies[low].state.pos[2]

    def die_radial():
        total = 0.0
        for i in die_ids:
            f = O.forces.f(i)
            c = O.bodies[i].state.pos
            r = math.hypot(c[0], c[1])
            total += (f[0] * c[0] + f[1] * c[1]) / r if r > 0 else 0.0
        return total

    def mean_interaction_force():
        s, k = 0.0, 0
        for I in O.interactions:
            if I.isReal:
                s += (I.phys.normalForce + I.phys.shearForce).norm()
                k += 1
        return (s / k if k else 0.0), k

    def snapshot(kind, rho_target, wall, cpu, extra=None):
        fmean, contacts = mean_interaction_force()
        h = gap()
        radial = die_radial()
        rec = {"kind": kind, "rho_target": rho_target, "rho": solid / (area * h), "gap": h, "iter": O.iter,
               "sigma_up": O.forces.f(up)[2] / area, "sigma_low": -O.forces.f(low)[2] / area,
               "die_radial_force": radial, "die_pressure": radial / (math.pi * D * h),
               "unbalanced": utils.unbalancedForce(), "unbalanced_max": utils.unbalancedForce(True),
               "mean_interaction_force": fmean, "interactions": contacts, "wall": wall, "cpu": cpu}
        rec.update(extra or {})
        return rec

    states = sorted({round(s, 10) for s in args.states if s <= args.rho_final + 1e-12} | {args.rho_final})
    relax_at = sorted({round(s, 10) for s in args.relax_at})
    result = {"engine": "yade", "version": O.version if hasattr(O, "version") else "", "n": n, "radius": R,
              "die_diameter": D, "bed_digest": bed.get("digest"), "bed_name": bed.get("name"),
              "settings": {"E": args.E, "nu": args.nu, "density": args.density, "damping": args.damping,
                           "dt_factor": args.dt_factor, "dt": dt, "segments": args.segments, "walls": args.walls,
                           "punch_poisson": O.materials[pm].poisson, "die_poisson": O.materials[dm].poisson,
                           "velocity": args.velocity, "velocity_over_R_per_step": args.velocity * dt / R,
                           "rho_final": args.rho_final, "relax_tol": args.relax_tol,
                           "relax_seconds": args.relax_seconds, "threads": os.environ.get("OMP_NUM_THREADS", "")},
              "rho_start": solid / (area * top), "top_start": top, "states": [], "relaxed": [],
              "status": "running"}
    try:
        import yade.config
        result["version"] = yade.config.version
    except Exception:  # noqa: BLE001 - the version is informational
        pass
    write(args.out, result)
    print(f"yade_die: N = {n}, dt = {dt:.3e} s, v = {args.velocity} m/s = {args.velocity * dt / R:.3e} R/step, "
          f"rho from {result['rho_start']:.4f} to {args.rho_final}", flush=True)

    O.bodies[up].state.vel = (0, 0, -args.velocity)
    compaction_wall = compaction_cpu = 0.0

    def run(steps):
        nonlocal compaction_wall, compaction_cpu
        w, c = time.perf_counter(), time.process_time()
        O.run(steps, True)
        compaction_wall += time.perf_counter() - w
        compaction_cpu += time.process_time() - c

    for rho_t in states:
        h_t = solid / (area * rho_t)
        remaining = gap() - h_t
        if remaining < 0:
            continue
        steps = int(round(remaining / (args.velocity * dt)))
        chunk = max(1, int(0.005 * h_t / (args.velocity * dt)))  # progress every 0.5 % of the gap
        done = 0
        while done < steps and compaction_wall < args.max_seconds:
            k = min(chunk, steps - done)
            run(k)
            done += k
            print(f"  iter {O.iter:8d} rho {solid / (area * gap()):.4f} sigma_up {O.forces.f(up)[2] / area:.3e} "
                  f"unbalanced {utils.unbalancedForce():.2e} wall {compaction_wall:7.1f} s", flush=True)
        if done < steps:
            result["status"] = f"stopped by --max-seconds {args.max_seconds:g} before rho = {rho_t}"
            result["states"].append(snapshot("compaction", None, compaction_wall, compaction_cpu))
            write(args.out, result)
            break
        rec = snapshot("compaction", rho_t, compaction_wall, compaction_cpu)
        result["states"].append(rec)
        print("STATE " + json.dumps(rec), flush=True)
        write(args.out, result)

        if any(abs(rho_t - r) < 1e-9 for r in relax_at):
            last = abs(rho_t - args.rho_final) < 1e-9
            if not last:
                O.saveTmp("vs_yade_branch")
            O.bodies[up].state.vel = (0, 0, 0)
            w, c, it0 = time.perf_counter(), time.process_time(), O.iter
            trace = []
            while True:
                O.run(args.relax_chunk, True)
                unb = utils.unbalancedForce()
                elapsed = time.perf_counter() - w
                trace.append([O.iter - it0, elapsed, unb])
                if unb < args.relax_tol or elapsed > args.relax_seconds:
                    break
            rel = snapshot("relaxed", rho_t, time.perf_counter() - w, time.process_time() - c,
                           {"relax_steps": O.iter - it0, "reached_tol": unb < args.relax_tol,
                            "trace": trace[:: max(1, len(trace) // 50)]})
            result["relaxed"].append(rel)
            print("RELAXED " + json.dumps({k: v for k, v in rel.items() if k != "trace"}), flush=True)
            write(args.out, result)
            if not last:
                O.loadTmp("vs_yade_branch")
                O.bodies[up].state.vel = (0, 0, -args.velocity)
    else:
        result["status"] = "ok"
    result["compaction_wall"] = compaction_wall
    result["compaction_cpu"] = compaction_cpu
    write(args.out, result)
    print(f"yade_die: {result['status']}; compaction {compaction_wall:.1f} s wall, {compaction_cpu:.1f} s CPU",
          flush=True)
    return 0


if __name__ == "__main__":  # yade runs its script as __main__
    rc = main(sys.argv[1:])
    if rc:
        sys.exit(rc)
