"""Sequential convex steps for one hard step: does a method whose model keeps the force law exact and linearizes
only the geometry cross the first jammed step in fewer linear solves than L-BFGS takes iterations?
(studies/solver_onset.md, section 8.)

bench/onset_valley.py found that along L-BFGS's path the energy's quadratic model fails within 20-200
iterations (contacts open), while the gaps stay linear in the moves for about a thousand. This probe solves
the step that way. At the current state x_k every candidate contact's overlap is linearized,
overlap_c - a_c.dx, and the model

    S(dx) = sum_c W(max(0, overlap_c - a_c.dx)) + walls + mu |dx|^2 / 2

is minimized exactly (it is convex: W is convex and its argument linear) by Newton's method with a
backtracking line search; each Newton iteration is one sparse linear solve (SuperLU, COLAMD ordering). The
step is taken when the true energy falls, and mu is a trust-region weight: smaller after a step whose energy
fell as the model said, larger after one that did not. The loop starts one L-BFGS iteration into the step and
ends when |r|_inf / f_mean <= tol on the true energy (the engine's criterion) or after --outer steps. Then L-BFGS
solves the step from the same start, and the two end states are compared particle by particle.

The energy is onset_valley.DieEnergy's (single radius, Storakers, flat die wall). The hardest step of a
2 000-sphere run:

    build/bin/compacta compact --n 2000 --diameter 5.4e-3 --m 1 --rho-max 0.65 --out b2k_m1.h5
    PYTHONPATH=build/python:py /usr/bin/python3 bench/onset_scp.py b2k_m1.h5 --records 182 --outer 40
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from onset_step import solver, step_scene  # noqa: E402
from onset_valley import DieEnergy, state_after  # noqa: E402


def lbfgs_end(recording, records):
    """The state L-BFGS ends the step in, its iterations and CPU seconds."""
    with tempfile.TemporaryDirectory() as folder:
        scene = step_scene(recording, records, None, folder, solver("lbfgs", 0))
        start = time.process_time()
        scene.run(1)
        return scene.positions.copy(), scene.relaxation["iterations"], time.process_time() - start


class LinearizedModel:
    """S(dx) of the module docstring at a state x: the candidate pairs within `margin` of touching and the
    walls within it, their gaps and gradients frozen at x."""

    def __init__(self, energy: DieEnergy, x, margin):
        self.e = energy
        ij, d, dist = energy.pairs(x, margin)
        n = d / dist[:, None]
        rows = np.repeat(np.arange(len(ij)), 6)
        cols = np.concatenate([3 * ij[:, [1]] + np.arange(3), 3 * ij[:, [0]] + np.arange(3)], axis=1).ravel()
        vals = np.concatenate([n, -n], axis=1).ravel()
        self.pairs = sp.csr_matrix((vals, (rows, cols)), shape=(len(ij), 3 * len(x)))  # a_c: d(distance)/dx
        self.overlap = 2.0 * energy.radius - dist
        # delta grows along u = d delta/dx (for the die, linearized): one row per wall contact
        walls = energy.wall_contacts(x, margin)
        particles = np.concatenate([k for k, _, _, _ in walls])
        grows = np.concatenate([u for _, u, _, _ in walls])
        self.wall_overlap = np.concatenate([delta for _, _, delta, _ in walls])
        self.walls = sp.csr_matrix((grows.ravel(), (np.repeat(np.arange(particles.size), 3),
                                                    (3 * particles[:, None] + np.arange(3)).ravel())),
                                   shape=(particles.size, 3 * len(x)))

    def overlaps(self, dx):
        return self.overlap - self.pairs @ dx, self.wall_overlap + self.walls @ dx

    def value(self, dx, mu):
        g, w = self.overlaps(dx)
        return (self.e.work(np.maximum(g, 0.0)).sum() + 0.5 * self.e.work(2.0 * np.maximum(w, 0.0)).sum()
                + 0.5 * mu * dx @ dx)

    def gradient_hessian(self, dx, mu):
        g, w = self.overlaps(dx)
        g, w = np.maximum(g, 0.0), np.maximum(w, 0.0)
        grad = -self.pairs.T @ self.e.force(g) + self.walls.T @ self.e.force(2.0 * w) + mu * dx
        stiff_pairs = np.where(g > 0, self.e.stiffness(np.where(g > 0, g, 1.0)), 0.0)
        stiff_walls = np.where(w > 0, 2.0 * self.e.stiffness(np.where(w > 0, 2.0 * w, 1.0)), 0.0)
        hess = (self.pairs.T @ sp.diags(stiff_pairs) @ self.pairs + self.walls.T @ sp.diags(stiff_walls) @ self.walls
                + mu * sp.identity(dx.size))
        return grad, hess.tocsc()


def minimize_model(model, mu, inner_tol, max_inner):
    """Newton with backtracking on the convex model: the step dx and the linear solves it took."""
    dx = np.zeros(model.pairs.shape[1])
    value = model.value(dx, mu)
    solves = 0
    for _ in range(max_inner):
        grad, hess = model.gradient_hessian(dx, mu)
        if np.abs(grad).max() <= inner_tol:
            break
        p = sla.spsolve(hess, -grad, permc_spec="COLAMD")
        solves += 1
        t, slope = 1.0, grad @ p
        while True:
            trial = model.value(dx + t * p, mu)
            if trial <= value + 1e-4 * t * slope or t < 1e-8:
                break
            t *= 0.5
        dx, value = dx + t * p, trial
    return dx, solves


def residual_ratio(energy, x):
    """|r|_inf / f_mean of the true energy: the largest particle force over the mean force of the touching
    contacts (pairs and walls)."""
    g = energy.gradient(x)
    _, _, dist = energy.pairs(x)
    forces = [energy.force(2.0 * energy.radius - dist)]
    forces += [energy.force(2.0 * delta) for _, _, delta, _ in energy.wall_contacts(x)]
    forces = np.concatenate(forces)
    forces = forces[forces > energy.force(2e-9 * energy.radius)]
    return np.sqrt((g ** 2).sum(axis=1).max()) / forces.mean()


def convex_steps(energy, x, tol, margin, outer, inner):
    """The trust-region loop of the module docstring from x, one table row per step: the end state, its
    energy, the steps and the Newton solves taken."""
    mu, solves, e = None, 0, energy.energy(x)
    e0 = e
    print("| step | \\|r\\|∞/f̄ before | mu / mean stiffness | Newton solves | rms move / R | taken | "
          "energy after [J] | energy / start |")
    print("|---|---|---|---|---|---|---|---|")
    for steps in range(outer):
        ratio = residual_ratio(energy, x)
        if ratio <= tol:
            break
        model = LinearizedModel(energy, x, margin)
        if mu is None:  # a thousandth of the contacts' mean stiffness, per unit move
            _, hess = model.gradient_hessian(np.zeros(3 * len(x)), 0.0)
            stiffness = hess.diagonal()[hess.diagonal() > 0].mean()
            mu = 1e-3 * stiffness
        inner_tol = 0.01 * np.abs(energy.gradient(x)).max()  # an inexact step: the outer loop corrects it
        dx, used = minimize_model(model, mu, inner_tol, inner)
        solves += used
        predicted = model.value(np.zeros_like(dx), mu) - model.value(dx, mu)
        trial = x + dx.reshape(-1, 3)
        e_trial = energy.energy(trial)
        quality = (e - e_trial) / predicted if predicted > 0 else -1.0
        taken = e_trial < e
        print(f"| {steps} | {ratio:.2e} | {mu / stiffness:.1e} | {used} | "
              f"{np.sqrt((dx ** 2).reshape(-1, 3).sum(axis=1).mean()) / energy.radius:.2e} | "
              f"{'yes' if taken else 'no'} | {min(e, e_trial):.6e} | {min(e, e_trial) / e0:.4f} |", flush=True)
        if taken:
            x, e = trial, e_trial
        # Below about 1e-6 of the stiffness the weight no longer bounds the move, and a model whose floppy
        # directions are free (open contacts cost nothing) sends spheres off by a radius: keep it above.
        mu = max(mu / 4.0, 1e-6 * stiffness) if quality > 0.75 else (mu * 4.0 if quality < 0.25 else mu)
    else:
        steps = outer
    return x, e, steps, solves


def step_arguments(doc):
    """The arguments every probe of one step takes: the recording, the step, the end criterion."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording")
    ap.add_argument("--records", type=int, required=True, help="the step after this many records")
    ap.add_argument("--tol", type=float, default=1e-9, help="|r|_inf / f_mean at the end (the engine's default)")
    return ap


def step_start(args):
    """The step's start one L-BFGS iteration in, and its energy."""
    x, walls, radius, law = state_after(args.recording, args.records, 1)
    return x, DieEnergy(walls, radius, law)


def compare_with_lbfgs(energy, x, e, args, what):
    """Solve the step with L-BFGS from the same start and print both ends (`what` describes the probe's)."""
    end, iterations, lbfgs_cpu = lbfgs_end(args.recording, args.records)
    apart = np.linalg.norm(x - end, axis=1) / energy.radius
    print(f"\n{what}, end |r|∞/f̄ {residual_ratio(energy, x):.2e}, energy {e:.6e}; L-BFGS: {iterations} iterations, "
          f"{lbfgs_cpu:.1f} s, energy {energy.energy(end):.6e}, |r|∞/f̄ {residual_ratio(energy, end):.2e}; the two "
          f"end states apart: max {apart.max():.2e} R, median {np.median(apart):.2e} R")


def main():
    ap = step_arguments(__doc__)
    ap.add_argument("--margin", type=float, default=0.02, help="candidate gaps, as a fraction of 2R")
    ap.add_argument("--outer", type=int, default=200, help="at most this many convex steps")
    ap.add_argument("--inner", type=int, default=30, help="at most this many Newton iterations per step")
    args = ap.parse_args()
    x, energy = step_start(args)
    start = time.process_time()
    x, e, steps, solves = convex_steps(energy, x, args.tol, args.margin, args.outer, args.inner)
    cpu = time.process_time() - start
    compare_with_lbfgs(energy, x, e, args, f"convex steps: {steps}, Newton solves {solves}, CPU {cpu:.1f} s")


if __name__ == "__main__":
    main()
