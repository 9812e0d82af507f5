"""Perfect lattices and reference packings, for the structure tests and the lattice references.

Each generator returns (positions (N, 3), box (3,)) for a periodic cell of n x n x n unit cells; the
nearest-neighbour distance is `spacing`. Positions lie in [0, box).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def _tile(basis, cell, n):
    basis = np.asarray(basis, float)
    cell = np.asarray(cell, float)
    index = np.stack(np.meshgrid(np.arange(n[0]), np.arange(n[1]), np.arange(n[2]), indexing="ij"),
                     axis=-1).reshape(-1, 3)
    positions = (index[:, None, :] * cell + basis[None, :, :]).reshape(-1, 3)
    return positions, cell * np.asarray(n)


def fcc_lattice(n: int, spacing: float = 1.0):
    """Face-centred cubic, cube edges along x, y, z ((100) planes normal to z, a/2 apart)."""
    a = spacing * np.sqrt(2.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * a
    return _tile(basis, [a, a, a], (n, n, n))


def bcc_lattice(n: int, spacing: float = 1.0):
    """Body-centred cubic (8 nearest neighbours at spacing, 6 more at 2 spacing/sqrt(3))."""
    a = 2.0 * spacing / np.sqrt(3.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0.5]]) * a
    return _tile(basis, [a, a, a], (n, n, n))


def hcp_lattice(n: int, spacing: float = 1.0):
    """Hexagonal close-packed, c axis along z, ideal c/a = sqrt(8/3); orthorhombic cell of 4 sites
    (a, sqrt(3) a, c), so the periodic box is n x n x n of those cells."""
    a = spacing
    c = np.sqrt(8.0 / 3.0) * a
    s3 = np.sqrt(3.0)
    basis = np.array([[0, 0, 0], [a / 2, s3 * a / 2, 0], [a / 2, s3 * a / 6, c / 2], [0, 2 * s3 * a / 3, c / 2]])
    return _tile(basis, [a, s3 * a, c], (n, n, n))


def poisson_points(n: int, box, rng) -> np.ndarray:
    """n independent uniform points in [0, box)^3 (the ideal gas)."""
    return rng.random((n, 3)) * np.asarray(box, float)


def random_sequential_addition(n: int, diameter: float, box, rng, max_tries: int | None = None) -> np.ndarray:
    """Hard spheres of the given diameter placed one at a time at uniform random positions, a trial
    rejected when it overlaps a placed sphere (minimum image in the periodic box). Disordered up to
    the RSA jamming fraction 0.38; asking for more than the tries allow raises ValueError."""

    box = np.asarray(box, float)
    max_tries = 200 * n if max_tries is None else max_tries
    placed = np.empty((n, 3))
    count = 0
    tries = 0
    tree, tree_count = None, 0
    pending = []
    while count < n:
        if tries > max_tries:
            raise ValueError(f"random sequential addition placed only {count} of {n} spheres in {max_tries} tries")
        tries += 1
        trial = rng.random(3) * box
        if tree is not None and tree.query_ball_point(trial, diameter, return_length=True) > 0:
            continue
        if pending:
            d = np.asarray(pending) - trial
            d -= box * np.round(d / box)
            if np.any(np.einsum("ij,ij->i", d, d) < diameter * diameter):
                continue
        placed[count] = trial
        pending.append(trial)
        count += 1
        if len(pending) >= 256:                 # rebuild the tree in batches: O(n log n) overall
            tree_count = count
            tree = cKDTree(placed[:tree_count], boxsize=box)
            pending = []
    return placed
