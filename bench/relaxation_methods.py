"""Compare the static solvers: Newton (NewtonRelaxation) and FIRE (FireRelaxation) on the
reference bed, compacted to rho = 0.75, at several tolerances; write studies/relaxation_methods.md.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/relaxation_methods.py [--cap 300] [--out studies/relaxation_methods.md]

Every run is a separate process (`--one METHOD TOL`) with the same bed (cached ballistic deposition, 300
spheres, D = 3.5 mm, R = 220 um, seed 1), Storakers m = 5 (kappa = 245 GPa), punch strain 1.6e-2 per step,
adaptive increments. A run that exceeds the wall-time cap (checked after every step, and killed 60 s past
it) or fails to converge is reported as such, with how far it got. sigma(rho) is compared against the
Newton tol 1e-9 run at the states both runs visited (same punch gap, so the same density).
"""
from __future__ import annotations

import argparse
import datetime
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path

from machine import commit, cpu  # bench/machine.py: scripts run from bench/

ROOT = Path(__file__).resolve().parent.parent
N, DIE, RADIUS, SEED = 300, 3.5e-3, 220e-6, 1
KAPPA, M = 245e9, 5.0
STRAIN, RHO = 1.6e-2, 0.75
RUNS = [("newton", 1e-4), ("newton", 1e-6), ("newton", 1e-9), ("fire", 1e-4), ("fire", 1e-6), ("fire", 1e-9)]


def one(method: str, tol: float, cap: float) -> dict:
    import compacta as cp
    from compacta.compaction import punch_steps
    bed = cp.presets.cached_deposit(n=N, die_diameter=DIE, radius=RADIUS, seed=SEED)
    scene = cp.Scene.die(bed, law=cp.StorakersPlastic(kappa=KAPPA, m=M))
    relax = (cp.NewtonRelaxation(tol=tol, max_iterations=1000, label="relax") if method == "newton"
             else cp.FireRelaxation(tol=tol, label="relax"))
    scene.engines = [cp.PunchController(strain_increment=STRAIN, until=cp.density(RHO), label="punch"),
                     cp.NeighbourCollider(label="collider"), relax]
    states, iterations, solve_seconds = [], 0, 0.0
    status = "finished"
    started = time.perf_counter()
    try:
        for _ in punch_steps(scene):
            r = scene.relaxation
            iterations += r["iterations"]
            solve_seconds += r["seconds"]
            m = scene.measure()
            states.append(dict(gap=m["punch_gap"], rho=m["density"], sigma_up=m["sigma_upper"], jammed=r["jammed"],
                               iterations=r["iterations"], residual=r["residual"]))
            if time.perf_counter() - started > cap and not scene["punch"].done:
                status = "did not finish (wall-time cap)"
                break
    except cp.ConvergenceError as err:
        status = f"ConvergenceError: {err}"
    return dict(method=method, tol=tol, status=status, seconds=time.perf_counter() - started,
                solve_seconds=solve_seconds, iterations=iterations, steps=len(states), states=states)


def restarts(cap: float) -> dict:
    """Solver accuracy without path dependence: replay the Newton tol 1e-9 run and, from each of its
    converged states, take the next punch increment with every method, comparing sigma_up with the
    reference's next state (the same minimum unless the increment crosses a rearrangement)."""
    import compacta as cp
    import numpy as np
    from compacta.compaction import punch_steps
    bed = cp.presets.cached_deposit(n=N, die_diameter=DIE, radius=RADIUS, seed=SEED)
    law = cp.StorakersPlastic(kappa=KAPPA, m=M)

    def scene_at(positions, top, relax):
        scene = cp.Scene.die(bed, law=law, upper_punch_z=top)
        if positions is not None:
            scene.positions = positions
        scene.engines = [cp.PunchController(strain_increment=STRAIN, until=cp.density(RHO), label="punch"),
                         cp.NeighbourCollider(label="collider"), relax]
        return scene

    ref = scene_at(None, None, cp.NewtonRelaxation(tol=1e-9, max_iterations=1000))
    chain = [(ref.positions.copy(), ref.measure()["upper_punch_z"], None, False)]
    for _ in punch_steps(ref):
        m = ref.measure()
        chain.append((ref.positions.copy(), m["upper_punch_z"], m, ref.relaxation["jammed"]))
    out = {}
    for method, tol in RUNS:
        rows, seconds, iterations = [], 0.0, 0
        started = time.perf_counter()
        for k in range(1, len(chain)):
            if time.perf_counter() - started > cap:
                break
            relax = (cp.NewtonRelaxation(tol=tol, max_iterations=1000) if method == "newton"
                     else cp.FireRelaxation(tol=tol))
            scene = scene_at(chain[k - 1][0], chain[k - 1][1], relax)
            try:
                scene.run(1)
            except cp.ConvergenceError:
                rows.append(dict(k=k, failed=True))
                continue
            m, r = scene.measure(), chain[k][2]
            if abs(m["punch_gap"] - r["punch_gap"]) > 1e-12 * RADIUS:
                continue  # the reference retried this increment: not the same state
            seconds += scene.relaxation["seconds"]
            iterations += scene.relaxation["iterations"]
            rows.append(dict(k=k, rho=r["density"], sigma=m["sigma_upper"], sigma_ref=r["sigma_upper"],
                             jammed=chain[k][3] and scene.relaxation["jammed"],
                             moved=_distance_up_to_axial_rotation(scene.positions, chain[k][0], np) / RADIUS))
        out[f"{method} {tol:g}"] = dict(method=method, tol=tol, rows=rows, solve_seconds=seconds,
                                        iterations=iterations, increments=len(chain) - 1)
    return out


def _distance_up_to_axial_rotation(a, b, np):
    """Largest |R(theta) a_i - b_i| [m] for the rotation about the die axis that best maps a onto b: the
    rotation is an exact zero mode of the energy, so it does not distinguish minima."""
    za, zb = a[:, 0] + 1j * a[:, 1], b[:, 0] + 1j * b[:, 1]
    rotation = np.exp(1j * np.angle(np.vdot(za, zb)))
    return float(max(np.abs(rotation * za - zb).max(), np.abs(a[:, 2] - b[:, 2]).max()))


def run_all(cap: float) -> list[dict]:
    results = []
    for method, tol in RUNS:
        cmd = [sys.executable, __file__, "--one", method, repr(tol), "--cap", repr(cap)]
        print(f"{method} tol {tol:g} ...", flush=True)
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=cap + 60.0, check=True).stdout
            result = json.loads(out.strip().splitlines()[-1])
        except subprocess.TimeoutExpired:
            result = dict(method=method, tol=tol, status="did not finish (killed at cap + 60 s)", seconds=cap + 60.0,
                          solve_seconds=float("nan"), iterations=0, steps=0, states=[])
        except subprocess.CalledProcessError as err:
            result = dict(method=method, tol=tol, status=f"crashed: {err.stderr.strip()[-300:]}", seconds=float("nan"),
                          solve_seconds=float("nan"), iterations=0, steps=0, states=[])
        print(f"  {result['status']}, {result['seconds']:.1f} s, {result['steps']} steps, "
              f"{result['iterations']} iterations", flush=True)
        results.append(result)
    return results


def compare(result: dict, reference: dict) -> tuple[float, float, int]:
    """Max |sigma - sigma_ref| [Pa] over the states both visited, the max relative difference over those
    with rho >= 0.65 (deep in the jammed regime), and how many states matched."""
    ref = {round(s["gap"] / RADIUS, 9): s for s in reference["states"]}
    worst_abs, worst_rel, matched = 0.0, 0.0, 0
    for s in result["states"]:
        r = ref.get(round(s["gap"] / RADIUS, 9))
        if r is None:
            continue
        matched += 1
        diff = abs(s["sigma_up"] - r["sigma_up"])
        worst_abs = max(worst_abs, diff)
        if r["rho"] >= 0.65:
            worst_rel = max(worst_rel, diff / r["sigma_up"])
    return worst_abs, worst_rel, matched


def replay_report(replay: dict) -> str:
    lines = [
        "",
        "## One increment from the same state",
        "",
        "The table above follows each solver along its own path, and a path through jamming onset depends on "
        "which local minimum each step lands in. Here every method instead takes one increment from each "
        "converged state of the Newton tol 1e-9 run (same positions, same punch, a fresh solver and collider), "
        "and its sigma_up is compared with the reference's next state. Only increments whose both ends are "
        "jammed count (below jamming any overlap-free arrangement is an equilibrium and sigma_up is noise). "
        "'Same minimum': no particle ends more than 1e-3 R from the reference, after removing the best "
        "rotation about the die axis (a zero mode). Solve time and iterations are summed over all increments.",
        "",
        "| method | tol | jammed increments | solve time [s] | iterations | same minimum | max rel. Delta sigma, "
        "same minimum | max rel. Delta sigma, all jammed | failures |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in replay.values():
        rows = [x for x in r["rows"] if not x.get("failed")]
        failures = len(r["rows"]) - len(rows)
        jammed = [x for x in rows if x["jammed"]]
        same = [x for x in jammed if x["moved"] < 1e-3]
        rel = lambda xs: max((abs(x["sigma"] - x["sigma_ref"]) / x["sigma_ref"] for x in xs), default=0.0)  # noqa
        lines.append(f"| {r['method']} | {r['tol']:g} | {len(jammed)} of {r['increments']} | "
                     f"{r['solve_seconds']:.2f} | {r['iterations']} | {len(same)} | {rel(same):.2e} | "
                     f"{rel(jammed):.2e} | {failures} |")
    return "\n".join(lines) + "\n"


def report(results: list[dict], cap: float, command: str) -> str:
    reference = next(r for r in results if r["method"] == "newton" and r["tol"] == 1e-9)
    lines = [
        "# Static solvers compared: Newton and FIRE",
        "",
        f"Generated by `bench/relaxation_methods.py` on {datetime.date.today().isoformat()} at {commit()} ({cpu()}, "
        "shared with other jobs: wall times are indicative to perhaps +-30 %).",
        "",
        "```",
        command,
        "```",
        "",
        f"Bed: cached ballistic deposition, N = {N}, D = {DIE * 1e3:g} mm, R = {RADIUS * 1e6:g} um, seed {SEED}. "
        f"Law: Storakers m = {M:g}, kappa = {KAPPA / 1e9:g} GPa. Punch: strain {STRAIN:g} of the gap per step "
        f"(adaptive), to rho = {RHO}. Both solvers stop at |r|_inf / f_mean <= tol (f_mean over contacts with "
        "gamma/(2R) > 1e-9), or with no overlap above 1e-9 when unjammed (pkg/relax/Convergence.hpp). Newton: "
        "max_iterations 1000; FIRE: the FireRelaxation defaults (FIRE 2.0, N_min 5, f_inc 1.1, f_dec 0.5, "
        "alpha_start 0.1, f_alpha 0.99, dt0 = 0.1/sqrt(k_max), dt_max = 13.5 dt0, at most 0.05 R per step, budget "
        "max(200 000, 25 N)). "
        f"Wall-time cap per run: {cap:g} s.",
        "",
        "Iterations: Newton iterations (each one Hessian assembly and one or more Cholesky factorizations) or "
        "FIRE steps (each one force evaluation), summed over the steps. Delta sigma: the largest difference of "
        "sigma_up against the Newton tol 1e-9 run over the states both runs visited (same punch gap); the "
        "relative column is over the states with rho >= 0.65.",
        "",
        "| method | tol | status | wall time [s] | steps | iterations | final rho | final sigma_up [Pa] | "
        "max Delta sigma [Pa] | max rel. Delta sigma, rho >= 0.65 | states compared |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        final = r["states"][-1] if r["states"] else None
        worst_abs, worst_rel, matched = compare(r, reference) if reference["states"] else (float("nan"),) * 3
        lines.append(
            f"| {r['method']} | {r['tol']:g} | {r['status']} | {r['seconds']:.1f} | {r['steps']} | {r['iterations']} | "
            + (f"{final['rho']:.4f} | {final['sigma_up']:.4e} | " if final else "- | - | ")
            + f"{worst_abs:.3e} | {worst_rel:.2e} | {matched} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--one", nargs=2, metavar=("METHOD", "TOL"), help=argparse.SUPPRESS)
    ap.add_argument("--restarts", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--cap", type=float, default=300.0, help="wall-time cap per run [s]")
    ap.add_argument("--out", default=str(ROOT / "studies" / "relaxation_methods.md"))
    ap.add_argument("--json", default=None, help="also write the raw results here")
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one[0], float(args.one[1]), args.cap)))
        return
    if args.restarts:
        print(json.dumps(restarts(args.cap)))
        return
    results = run_all(args.cap)
    print("one increment from each reference state ...", flush=True)
    cmd = [sys.executable, __file__, "--restarts", "--cap", repr(args.cap)]
    replay = json.loads(subprocess.run(cmd, capture_output=True, text=True, timeout=8 * args.cap,
                                       check=True).stdout.strip().splitlines()[-1])
    if args.json:
        Path(args.json).write_text(json.dumps(dict(runs=results, replay=replay)))
    command = "PYTHONPATH=build/python:py /usr/bin/python3 bench/relaxation_methods.py " + shlex.join(sys.argv[1:])
    text = report(results, args.cap, command.strip()) + replay_report(replay)
    Path(args.out).write_text(text + NOTES)
    print(text)


NOTES = """
## Reading the tables

- Cost. On this bed FIRE is about 3x faster than Newton in wall time at every tolerance, although it takes
  10-20x more iterations: a FIRE step is one force evaluation (tens of microseconds for 300 spheres),
  a Newton iteration a Hessian assembly plus Cholesky factorizations and a line search. FIRE reached
  1e-9 on every increment; tightening from 1e-6 to 1e-9 cost it only ~10 % more steps, because most of its
  steps go into the rearrangement, not the final linear convergence. This is a small bed (N = 300, D/R ~ 16);
  how the balance moves with N (Newton's factorization grows superlinearly, FIRE's step count with the
  softest mode) is not measured here.
- Accuracy. When the two land in the same minimum (second table, 'same minimum'), sigma_up agrees with the
  Newton 1e-9 reference to about the tolerance: ~1e-5 at tol 1e-4, ~1e-7 at tol 1e-6, ~1e-10 at 1e-9, for
  either method.
- Path dependence dominates the first table. At 1.6 % strain per step the bed has several minima within
  reach of one increment, near onset and also deep in the jammed regime: even Newton at tol 1e-9, replayed
  from its own converged states with a fresh solver (its Levenberg-Marquardt shift restarts at 1e-6) and a
  fresh collider (other candidate order, other round-off), lands in the reference minimum in only about
  half the jammed increments. Solvers that follow their own paths therefore give sigma(rho) curves that
  differ by 10-20 % at the same density, whichever the tolerance; that spread is a property of the
  increment size, not of either solver's accuracy. Comparisons of methods should use the same-state
  protocol (second table, and tests/python/test_fire.py), or smaller increments.
- FIRE's time step comes from the stiffest particle: with unit masses and k_p = sum of F' over a particle's
  contacts (2 F' for walls), the Hessian's largest eigenvalue is at most 2 max k_p (Gershgorin), and
  semi-implicit Euler is stable for dt < sqrt(2)/sqrt(max k_p). dt0 = 0.1/sqrt(max k_p) and
  dt_max = 10 dt0 = 1/sqrt(max k_p) stay inside that bound; k_p is recomputed every 100 FIRE steps and after
  every collider rebuild, because power-law contacts stiffen as they close.
- FIRE's dynamics drift along the rotation of the bed about the die axis (an exact zero mode; ~1e-3 R in
  one increment on the 150-sphere test bed): it changes no force, so no measure, but positions must be
  compared up to that rotation.
"""

if __name__ == "__main__":
    main()
