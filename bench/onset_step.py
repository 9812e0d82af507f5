"""One punch increment from the last record of a `compacta compact` recording, solved by each candidate static
solver under each unjammed test: iterations, CPU seconds and the end state, as a markdown table
(studies/solver_onset.md). The hard step of the 6k bed at m = 1 is the one after
`compacta compact --preset 6k --m 1 --rho-max 0.6123 --out hard6k.h5`:

    PYTHONPATH=build/python:py /usr/bin/python3 bench/onset_step.py hard6k.h5 \\
        --solvers lbfgs fire newton gauss_newton --unjammed-fractions 0 0.05 --newton-iterations 60

Each solve starts from the recorded state with the recording's own punch (its schedule replayed, as `compacta
resume` does), so the increment is the one the run took next; a solver that does not converge within its budget
is reported as such (no retry at a smaller increment)."""
from __future__ import annotations

import argparse
import os
import resource
import tempfile

import compacta as cp
from compacta import resume


def cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def solver(name, newton_iterations):
    if name == "lbfgs":
        return cp.LbfgsRelaxation(label="relax")
    if name == "fire":
        return cp.FireRelaxation(label="relax")
    if name in ("newton", "gauss_newton"):  # CHOLMOD; no hand-over to FIRE, so the table shows Newton itself
        return cp.NewtonRelaxation(label="relax", fire_after=0, max_iterations=newton_iterations,
                                   gauss_newton=name == "gauss_newton")
    raise SystemExit(f"unknown solver {name!r}")


def one_step(recording, name, fraction, newton_iterations, folder):
    copy = os.path.join(folder, "source.h5")
    with cp.open(recording) as rec:
        records = len(rec)
    # The unjammed test under study, whatever the run recorded.
    resume.copy_complete_records(recording, copy, records, {"unjammed_fraction": fraction})
    scene = resume.resume_scene(copy, out=os.path.join(folder, "step.h5"), rho_max=0.99)
    engines = list(scene.engines)
    engines[[k for k, e in enumerate(engines) if e.label == "relax"][0]] = solver(name, newton_iterations)
    scene.engines = engines
    scene.max_step_retries = 0
    start = cpu_seconds()
    try:
        scene.run(1)
        r = scene.relaxation
        end = f"{'jammed' if r['jammed'] else 'unjammed'}, residual {r['residual']:.2e}"
        iterations = r["iterations"] + r["fire_iterations"]
        evaluations = r["energy_evaluations"]
    except cp.ConvergenceError as err:
        end, iterations, evaluations = f"not converged: {str(err)[:90]}", None, None
    return cpu_seconds() - start, iterations, evaluations, end, scene.measure()["density"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--solvers", nargs="+", default=["lbfgs", "fire"])
    p.add_argument("--unjammed-fractions", nargs="+", type=float, default=[0.0, 0.05])
    p.add_argument("--newton-iterations", type=int, default=60)
    args = p.parse_args()
    print("| solver | unjammed_fraction | iterations | energy evaluations | CPU [s] | end | rho after |")
    print("|---|---|---|---|---|---|---|")
    for name in args.solvers:
        for fraction in args.unjammed_fractions:
            with tempfile.TemporaryDirectory() as folder:
                cpu, its, evals, end, rho = one_step(args.recording, name, fraction, args.newton_iterations, folder)
            counts = " | ".join("–" if v is None else str(v) for v in (its, evals))
            print(f"| {name} | {fraction:g} | {counts} | {cpu:.1f} | {end} | {rho:.4f} |", flush=True)


if __name__ == "__main__":
    main()
