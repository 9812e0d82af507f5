"""How far do a second-order model of the energy and a linear model of the geometry hold along L-BFGS's path
through one hard step? (studies/solver_onset.md, section 8.)

The step after record K of a `compacta compact` recording (the first jammed step, say) is solved by L-BFGS and
stopped after `--at` iterations, and again after `--at` + W for each window W of `--windows`. L-BFGS is
deterministic, so the second state lies on the first one's path. Over each window dx, with the contacts of the
first state:
- the quadratic model of the energy, g.dx + dx'H dx / 2, against the energy's actual change: how far a Newton
  step's model holds;
- the linear geometry, gap_c - n_c.(dx_j - dx_i), against each contact's actual overlap: how far a model holds
  that keeps the force law exact and linearizes only the sphere-sphere distances;
- the contacts that open and form over the window, and how much of the quadratic model's error the opened ones
  make (its expansion of the energy does not stop at zero overlap).

The energy, its gradient and its Hessian are evaluated here, in numpy, for the die scene of a single-radius
power law (F = C gamma^p between spheres, a wall as a mirror sphere: F(2 delta), energy W(2 delta)/2, the die
wall flat, the recording's default). They are checked against finite differences on the first state. The 6k
bed's first jammed step (m = 1):

    build/bin/compacta compact --preset 6k --m 1 --rho-max 0.95 --out new6k95_m1.h5
    PYTHONPATH=build/python:py /usr/bin/python3 bench/onset_valley.py new6k95_m1.h5 --records 229 \\
        --at 20000 100000 --windows 20 200 2000
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

import compacta as cp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from onset_step import solver, step_scene  # noqa: E402


def state_after(recording, records, iterations):
    """The positions, walls, radius and law of the step after `records` records, L-BFGS stopped after
    `iterations` (the recorded law and settings; the step's punch moved as the run moved it)."""
    with tempfile.TemporaryDirectory() as folder:
        scene = step_scene(recording, records, None, folder, solver("lbfgs", 0, max_iterations=iterations))
        try:
            scene.run(1)
            raise SystemExit(f"the step converged within {iterations} iterations: choose fewer")
        except cp.ConvergenceError:
            pass  # stopped by its budget, where we asked
        radii = np.asarray(scene.radii)
        if np.ptp(radii) > 0:
            raise SystemExit("the probe's energy is for beds of one radius")
        with cp.open(recording) as rec:
            params = rec.parameters
        if params.get("law") != "storakers" or params.get("die_wall", "flat") != "flat":
            raise SystemExit("the probe's energy is for Storakers' law on a flat die wall")
        law = cp.StorakersPlastic(kappa=params["kappa"], m=params["m"]).pair(radii[0], radii[0])
        return scene.positions.copy(), scene.walls, float(radii[0]), law


class DieEnergy:
    """E(x) of a single-radius bed in a die: sum over touching pairs of W(gamma), over touching walls of
    W(2 delta)/2, with W(g) = C g^(p+1)/(p+1)."""

    def __init__(self, walls, radius, law):
        self.walls, self.radius = walls, radius
        self.c, self.p = law.coefficient, law.exponent

    def force(self, g):
        return self.c * g ** self.p

    def stiffness(self, g):
        return self.p * self.c * g ** (self.p - 1.0)

    def work(self, g):
        return self.c * g ** (self.p + 1.0) / (self.p + 1.0)

    def pairs(self, x, margin=0.0):
        """Pairs (i < j) closer than 2R (1 + margin): the touching ones at 0. x_j - x_i and the centre distance."""
        reach = 2.0 * self.radius * (1.0 + margin)
        ij = cKDTree(x).query_pairs(reach, output_type="ndarray")
        d = x[ij[:, 1]] - x[ij[:, 0]]
        dist = np.linalg.norm(d, axis=1)
        keep = dist < reach
        return ij[keep], d[keep], dist[keep]

    def wall_contacts(self, x, margin=0.0):
        """Per wall: the particles with delta > -2R margin (the touching ones at 0), the unit vector along which
        delta grows (d delta/dx), delta, and for the die its centre distances (the curvature of delta), for a
        plane None."""
        out = []
        floor = -2.0 * self.radius * margin
        for w in self.walls:
            if w["kind"] == "plane":
                normal = np.asarray(w["normal"], float)
                delta = self.radius - (x - np.asarray(w["point"], float)) @ normal
                k = np.nonzero(delta > floor)[0]
                out.append((k, np.tile(-normal, (k.size, 1)), delta[k], None))
            else:
                axis = np.asarray(w["axis"], float)
                rel = x[:, :2] - axis
                r = np.hypot(rel[:, 0], rel[:, 1])
                delta = self.radius + r - w["radius"]
                k = np.nonzero(delta > floor)[0]
                outward = np.zeros((k.size, 3))
                outward[:, :2] = rel[k] / r[k, None]
                out.append((k, outward, delta[k], r[k]))
        return out

    def energy(self, x):
        _, _, dist = self.pairs(x)
        e = self.work(2.0 * self.radius - dist).sum()
        for _, _, delta, _ in self.wall_contacts(x):
            e += 0.5 * self.work(2.0 * delta).sum()
        return e

    def gradient(self, x):
        ij, d, dist = self.pairs(x)
        along = self.force(2.0 * self.radius - dist)[:, None] * d / dist[:, None]
        g = np.zeros_like(x)
        np.add.at(g, ij[:, 0], along)
        np.add.at(g, ij[:, 1], -along)
        for k, grows, delta, _ in self.wall_contacts(x):
            np.add.at(g, k, self.force(2.0 * delta)[:, None] * grows)
        return g

    def hessian(self, x):
        """Sparse 3N x 3N: F' n n' - (F/d)(I - n n') per pair (the second term the geometry's), 2F'(2 delta)
        u u' per wall, plus F(2 delta)/r on the die's tangential plane."""
        ij, d, dist = self.pairs(x)
        n = d / dist[:, None]
        gamma = 2.0 * self.radius - dist
        nn = n[:, :, None] * n[:, None, :]
        blocks = (self.stiffness(gamma)[:, None, None] * nn
                  - (self.force(gamma) / dist)[:, None, None] * (np.eye(3)[None] - nn))
        entries = []
        for a, b, sign in ((ij[:, 0], ij[:, 0], 1), (ij[:, 1], ij[:, 1], 1), (ij[:, 0], ij[:, 1], -1),
                           (ij[:, 1], ij[:, 0], -1)):
            entries.append((a, b, sign * blocks))
        for k, grows, delta, r in self.wall_contacts(x):
            uu = grows[:, :, None] * grows[:, None, :]
            wall = 2.0 * self.stiffness(2.0 * delta)[:, None, None] * uu
            if r is not None:
                tangential = np.zeros_like(wall)
                tangential[:, 0, 0] = tangential[:, 1, 1] = 1.0
                wall += (self.force(2.0 * delta) / r)[:, None, None] * (tangential - uu)
            entries.append((k, k, wall))
        rows, cols, vals = [], [], []
        for a, b, blk in entries:
            for r_ in range(3):
                for c_ in range(3):
                    rows.append(3 * a + r_)
                    cols.append(3 * b + c_)
                    vals.append(blk[:, r_, c_])
        size = 3 * len(x)
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(size, size))


def finite_difference_check(model, x):
    """Relative errors of the directional derivative and of H v against central differences. The energy's
    difference takes the larger step: near a balanced state its change is small against its round-off."""
    v = np.random.default_rng(0).standard_normal(x.shape) * 1e-9 * model.radius
    slope = (model.energy(x + 100.0 * v) - model.energy(x - 100.0 * v)) / 200.0
    hv = (model.gradient(x + v) - model.gradient(x - v)).ravel() / 2.0
    exact = model.hessian(x) @ v.ravel()
    return abs(slope / (model.gradient(x) * v).sum() - 1.0), np.linalg.norm(hv - exact) / np.linalg.norm(exact)


def window_row(model, xa, xb):
    """One table row's numbers over the window xa -> xb, with the contacts of xa."""
    radius = model.radius
    ij, d, dist = model.pairs(xa)
    n = d / dist[:, None]
    overlap = 2.0 * radius - dist
    dx = xb - xa
    actual = 2.0 * radius - np.linalg.norm(xb[ij[:, 1]] - xb[ij[:, 0]], axis=1)
    linear = overlap - np.einsum("ij,ij->i", n, dx[ij[:, 1]] - dx[ij[:, 0]])
    error = np.abs(actual - linear)
    flat = dx.ravel()
    quadratic = model.gradient(xa).ravel() @ flat + 0.5 * flat @ (model.hessian(xa) @ flat)
    # Where the quadratic model goes wrong: per pair, W's second-order expansion in the overlap against W at
    # the overlap reached, over the pairs that opened (W is 0 past zero overlap; its expansion is not).
    change = actual - overlap
    expansion = model.force(overlap) * change + 0.5 * model.stiffness(overlap) * change ** 2
    opened = actual <= 0.0
    opened_error = (expansion + model.work(overlap))[opened].sum()
    before = {tuple(p) for p in ij}
    formed = sum(tuple(p) not in before for p in model.pairs(xb)[0])
    return {"contacts": len(ij), "dx_rms": np.sqrt((dx ** 2).sum(axis=1).mean()) / radius,
            "overlap": np.median(overlap) / radius, "change": np.median(np.abs(change)) / radius,
            "error": np.median(error) / radius, "error95": np.quantile(error, 0.95) / radius,
            "de": model.energy(xb) - model.energy(xa), "de_model": quadratic, "opened": int(opened.sum()),
            "formed": formed, "opened_error": opened_error}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording")
    ap.add_argument("--records", type=int, required=True, help="the step after this many records")
    ap.add_argument("--at", nargs="+", type=int, required=True, help="L-BFGS iterations into the step")
    ap.add_argument("--windows", nargs="+", type=int, default=[20, 200, 2000], help="iterations per window")
    args = ap.parse_args()
    print("| into the step | window | contacts | rms dx / R | median overlap / R | median overlap change / R | "
          "linear geometry's error / R: median, 95 % | energy change [J] | quadratic model's [J] | pair contacts "
          "opened, formed | the model's error from the opened ones [J] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for start in args.at:
        xa, walls, radius, law = state_after(args.recording, args.records, start)
        model = DieEnergy(walls, radius, law)
        slope_error, hessian_error = finite_difference_check(model, xa)
        # The slope's difference is the coarser check: W''' ~ gamma^-0.5 is large at the contacts that barely touch.
        if slope_error > 1e-3 or hessian_error > 1e-4:
            raise SystemExit(f"the energy's derivatives disagree with finite differences ({slope_error:.1e}, "
                             f"{hessian_error:.1e}): this scene is not the probe's")
        for window in args.windows:
            xb, _, _, _ = state_after(args.recording, args.records, start + window)
            r = window_row(model, xa, xb)
            print(f"| {start} | {window} | {r['contacts']} | {r['dx_rms']:.2e} | {r['overlap']:.2e} | "
                  f"{r['change']:.2e} | {r['error']:.1e}, {r['error95']:.1e} | {r['de']:.3e} | "
                  f"{r['de_model']:.3e} | {r['opened']}, {r['formed']} | {r['opened_error']:.3e} |", flush=True)


if __name__ == "__main__":
    main()
