"""Pseudo-transient continuation with direct solves for one hard step: how many sparse solves does it take
where L-BFGS takes tens of thousands of iterations? (studies/solver_onset.md, section 8.)

Each iteration solves (H + delta I) dx = -g at the current state with the true Hessian H of
onset_valley.DieEnergy (SuperLU, COLAMD ordering): an implicit Euler step of the gradient flow with time step
1/delta, linearized at the start of the step (Kelley and Keyes, SIAM J. Numer. Anal. 35 (1998) 508). delta
follows switched evolution relaxation, delta <- delta |g_new| / |g_old|, so the step grows towards Newton's
as the residual falls, inside [delta_min, delta_max] (fractions of the contacts' mean stiffness). The
minimization variant keeps the energy monotone: a step that raises it, or whose direction does not descend
(H is indefinite through its geometric term), is refused and delta raised tenfold. The loop starts one
L-BFGS iteration into the step, as onset_scp.py's does, and ends at |r|_inf / f_mean <= tol (the engine's
criterion) or after --solves solves. A row is printed every --every solves; compare its energy / start with an
L-BFGS trace of the same step (COMPACTA_DEBUG=1) to read off how many iterations one solve is worth.

    build/bin/compacta compact --n 2000 --diameter 5.4e-3 --m 1 --rho-max 0.65 --out b2k_m1.h5
    PYTHONPATH=build/python:py /usr/bin/python3 bench/onset_ptc.py b2k_m1.h5 --records 182 --solves 3000
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from onset_scp import compare_with_lbfgs, residual_ratio, step_arguments, step_start  # noqa: E402


def mean_stiffness(hessian):
    diagonal = hessian.diagonal()
    return diagonal[diagonal > 0].mean()


def continuation(energy, x, tol, solves, every, delta0, delta_min, delta_max):
    """The loop of the module docstring from x: the end state, its energy, the solves and refusals."""
    e = e0 = energy.energy(x)
    g = energy.gradient(x).ravel()
    hessian = energy.hessian(x)  # rebuilt only when the state moves: a refused step keeps it
    stiffness = mean_stiffness(hessian)
    delta = delta0 * stiffness
    refused = 0
    print("| solves | refused | delta / mean stiffness | energy / start | \\|r\\|∞/f̄ | "
          "rms move of the last step / R |")
    print("|---|---|---|---|---|---|")
    move = 0.0
    for k in range(1, solves + 1):
        shifted = (hessian + delta * sp.identity(g.size)).tocsc()
        try:
            dx = sla.spsolve(shifted, -g, permc_spec="COLAMD")
        except RuntimeError:  # exactly singular: a larger shift makes it regular
            dx = None
        descends = dx is not None and np.all(np.isfinite(dx)) and g @ dx < 0
        trial = x + dx.reshape(-1, 3) if descends else None
        e_trial = energy.energy(trial) if descends else np.inf
        if e_trial < e:
            g_new = energy.gradient(trial).ravel()
            delta = float(np.clip(delta * np.linalg.norm(g_new) / np.linalg.norm(g),
                                  delta_min * stiffness, delta_max * stiffness))
            move = np.sqrt((dx ** 2).reshape(-1, 3).sum(axis=1).mean()) / energy.radius
            x, e, g = trial, e_trial, g_new
            hessian = energy.hessian(x)
        else:
            refused += 1
            delta = min(10.0 * delta, delta_max * stiffness)
        ratio = residual_ratio(energy, x) if k % every == 0 or k == solves else None
        if ratio is not None:
            print(f"| {k} | {refused} | {delta / stiffness:.1e} | {e / e0:.4f} | {ratio:.2e} | {move:.2e} |",
                  flush=True)
            if ratio <= tol:
                return x, e, k, refused
    return x, e, solves, refused


def main():
    ap = step_arguments(__doc__)
    ap.add_argument("--solves", type=int, default=2000, help="at most this many linear solves")
    ap.add_argument("--every", type=int, default=25, help="a table row every this many solves")
    ap.add_argument("--delta0", type=float, default=1e-3, help="the first shift, a fraction of the mean stiffness")
    ap.add_argument("--delta-min", type=float, default=1e-8, help="the smallest shift (Newton's limit)")
    ap.add_argument("--delta-max", type=float, default=1e3, help="the largest shift (a gradient step's limit)")
    args = ap.parse_args()
    x, energy = step_start(args)
    start = time.process_time()
    x, e, solves, refused = continuation(energy, x, args.tol, args.solves, args.every, args.delta0,
                                         args.delta_min, args.delta_max)
    cpu = time.process_time() - start
    compare_with_lbfgs(energy, x, e, args, f"pseudo-transient continuation: {solves} solves ({refused} refused), "
                                           f"CPU {cpu:.1f} s")


if __name__ == "__main__":
    main()
