"""One punch increment from the last record of a `compacta compact` recording, solved by each candidate static
solver under each unjammed test: iterations, CPU seconds and the end state, as a markdown table
(studies/solver_onset.md). The hard step of the 6k bed at m = 1 is the one after
`compacta compact --preset 6k --m 1 --rho-max 0.6123 --out hard6k.h5`:

    PYTHONPATH=build/python:py /usr/bin/python3 bench/onset_step.py hard6k.h5 \\
        --solvers lbfgs fire newton gauss_newton --unjammed-fractions 0 0.05 --newton-iterations 60

Each solve starts from the recorded state with the recording's own punch (its schedule replayed, as `compacta
resume` does), so the increment is the one the run took next; a solver that does not converge within its budget
is reported as such (no retry at a smaller increment). `--records K` takes the step after the K-th record instead
of the last one (the first jammed step of a finished run, say).

Two further probes of L-BFGS:
- `--lbfgs-memory 8 32` solves the step with each number of curvature pairs;
- `--newton-after 5000 40000` runs L-BFGS for that many iterations into the step, then Newton with CHOLMOD
  (no FIRE hand-over, `--newton-iterations` at most) from where it stopped, at the same walls: does a
  second-order method finish a step once L-BFGS has done the rearranging?"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

import compacta as cp
from compacta import resume

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from path_study import cpu_seconds  # noqa: E402  (CPU seconds of this process)


def solver(name, newton_iterations, memory=8, max_iterations=None):
    if name == "lbfgs":
        return cp.LbfgsRelaxation(label="relax", memory=memory, max_iterations=max_iterations)
    if name == "fire":
        return cp.FireRelaxation(label="relax")
    if name in ("newton", "gauss_newton"):  # CHOLMOD; no hand-over to FIRE, so the table shows Newton itself
        return cp.NewtonRelaxation(label="relax", fire_after=0, max_iterations=newton_iterations,
                                   gauss_newton=name == "gauss_newton")
    raise SystemExit(f"unknown solver {name!r}")


def step_scene(recording, records, fraction, folder, relaxation):
    """The scene of the step after `records` records, with `relaxation` as its solver and no retries."""
    copy = os.path.join(folder, "source.h5")
    if records is None:
        with cp.open(recording) as rec:
            records = len(rec)
    # The unjammed test under study, whatever the run recorded (None: the recorded one).
    resume.copy_complete_records(recording, copy, records, {} if fraction is None else {"unjammed_fraction": fraction})
    scene = resume.resume_scene(copy, out=os.path.join(folder, "step.h5"), rho_max=0.99)
    engines = list(scene.engines)
    engines[[k for k, e in enumerate(engines) if e.label == "relax"][0]] = relaxation
    scene.engines = engines
    scene.max_step_retries = 0
    return scene


def outcome(scene):
    r = scene.relaxation
    end = f"{'jammed' if r['jammed'] else 'unjammed'}, residual {r['residual']:.2e}"
    return r["iterations"] + r["fire_iterations"], r["energy_evaluations"], end


def one_step(recording, records, name, fraction, newton_iterations, folder, memory=8):
    scene = step_scene(recording, records, fraction, folder, solver(name, newton_iterations, memory))
    start = cpu_seconds()
    try:
        scene.run(1)
        iterations, evaluations, end = outcome(scene)
    except cp.ConvergenceError as err:
        end, iterations, evaluations = f"not converged: {str(err)[:90]}", None, None
    return cpu_seconds() - start, iterations, evaluations, end, scene.measure()["density"]


def newton_after(recording, records, lbfgs_iterations, newton_iterations, folder):
    """L-BFGS stopped after `lbfgs_iterations` (its budget) inside the step, then Newton from that state at the
    same walls: the CPU seconds of each part and Newton's end."""
    scene = step_scene(recording, records, None, folder,
                       solver("lbfgs", newton_iterations, max_iterations=lbfgs_iterations))
    start = cpu_seconds()
    try:
        scene.run(1)
        return cpu_seconds() - start, 0.0, "L-BFGS converged within its budget: " + outcome(scene)[2]
    except cp.ConvergenceError:
        pass  # the state stays where L-BFGS stopped (no retries), the walls where the punch moved them
    lbfgs_cpu = cpu_seconds() - start
    # Only a collider and Newton: the punch does not move again, and nothing is recorded.
    scene.engines = [cp.NeighbourCollider(label="collider"), solver("newton", newton_iterations)]
    start = cpu_seconds()
    try:
        scene.run(1)
        its, _, end = outcome(scene)
        end = f"Newton {its} iterations: {end}"
    except cp.ConvergenceError as err:
        end = f"Newton not converged: {str(err)[:90]}"
    return lbfgs_cpu, cpu_seconds() - start, end


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--solvers", nargs="*", default=["lbfgs", "fire"])
    p.add_argument("--unjammed-fractions", nargs="+", type=float, default=[0.0, 0.05])
    p.add_argument("--newton-iterations", type=int, default=60)
    p.add_argument("--records", type=int, default=None, help="the step after this many records (default: all)")
    p.add_argument("--lbfgs-memory", nargs="+", type=int, default=[], help="L-BFGS curvature pairs to compare")
    p.add_argument("--newton-after", nargs="+", type=int, default=[],
                   help="L-BFGS iterations before Newton takes the step over")
    args = p.parse_args()
    print("| solver | unjammed_fraction | iterations | energy evaluations | CPU [s] | end | rho after |")
    print("|---|---|---|---|---|---|---|")
    runs = [(name, fraction, 8) for name in args.solvers for fraction in args.unjammed_fractions]
    runs += [("lbfgs", None, memory) for memory in args.lbfgs_memory]
    for name, fraction, memory in runs:
        with tempfile.TemporaryDirectory() as folder:
            cpu, its, evals, end, rho = one_step(args.recording, args.records, name, fraction,
                                                 args.newton_iterations, folder, memory)
        counts = " | ".join("–" if v is None else str(v) for v in (its, evals))
        label = name if memory == 8 else f"{name}, memory {memory}"
        shown = "recorded" if fraction is None else f"{fraction:g}"
        print(f"| {label} | {shown} | {counts} | {cpu:.1f} | {end} | {rho:.4f} |", flush=True)
    if args.newton_after:
        print("\n| L-BFGS iterations, then Newton | L-BFGS CPU [s] | Newton CPU [s] | end |\n|---|---|---|---|")
    for iterations in args.newton_after:
        with tempfile.TemporaryDirectory() as folder:
            lbfgs_cpu, newton_cpu, end = newton_after(args.recording, args.records, iterations,
                                                      args.newton_iterations, folder)
        print(f"| {iterations} | {lbfgs_cpu:.1f} | {newton_cpu:.1f} | {end} |", flush=True)


if __name__ == "__main__":
    main()
