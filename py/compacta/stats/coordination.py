"""Non-zero contacts, bulk particles, rattlers and the mean coordination number (SPEC section 5).

- A pair contact is non-zero when gamma / (R_i + R_j) > eps_tol (gamma/(2R) for identical spheres); a wall
  contact when gamma_w / (2 R_i) > eps_tol, gamma_w = 2 delta being the recording's `overlap` column.
- Bulk: centre at least `gap` from the die wall (R_D - r_perp >= gap) and from both punches.
- Rattlers: particles with fewer than 4 non-zero contacts, removed iteratively over the whole bed (a
  rattler's contacts no longer count for its neighbours, which may then become rattlers); wall contacts
  keep counting, since walls are never removed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RATTLER_MIN_CONTACTS = 4
# The criteria's defaults, for compacta analyze, a State and the compute objects alike: SPEC section 5's eps_tol,
# and the bulk's gap, at least 4 mean radii from the die wall and both punches.
DEFAULT_EPS_TOL = 5e-5
DEFAULT_GAP_IN_RADII = 4.0
# The force network: every contact the static solvers hold in force (their force_threshold, gamma/(2R) > 1e-9).
# Near the jamming onset most force-carrying overlaps are below DEFAULT_EPS_TOL, so the network at eps_tol is
# undercounted there; at this threshold it is the solver's own (doc/statistics.md, "Per recorded step").
NETWORK_EPS = 1e-9


def nonzero_pairs(pairs: dict, radii, eps_tol: float) -> np.ndarray:
    i, j = pairs["i"], pairs["j"]
    return pairs["overlap"] / (radii[i] + radii[j]) > eps_tol


def nonzero_walls(walls: dict, radii, eps_tol: float) -> np.ndarray:
    return walls["overlap"] / (2.0 * radii[walls["particle"]]) > eps_tol


def bulk_mask(positions, die_radius: float, lower_z: float, upper_z: float, gap: float) -> np.ndarray:
    """Particles whose centre is at least gap from the die wall and both punches.
    die_radius = 0 means no die (nothing to keep away from radially)."""
    positions = np.asarray(positions, float).reshape(-1, 3)
    z = positions[:, 2]
    mask = (z - lower_z >= gap) & (upper_z - z >= gap)
    if die_radius > 0:
        r_perp = np.hypot(positions[:, 0], positions[:, 1])
        mask &= die_radius - r_perp >= gap
    return mask


def contact_counts(n: int, i, j, wall_particle, active=None) -> np.ndarray:
    """Number of contacts per particle; pair contacts count only when both ends are active."""
    i = np.asarray(i, np.int64)
    j = np.asarray(j, np.int64)
    if active is not None:
        keep = active[i] & active[j]
        i, j = i[keep], j[keep]
    counts = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    counts += np.bincount(np.asarray(wall_particle, np.int64), minlength=n)
    return counts


def non_rattlers(n: int, i, j, wall_particle, min_contacts: int = RATTLER_MIN_CONTACTS):
    """Mask of particles left after iterative rattler removal, and their counts in that network."""
    active = np.ones(n, bool)
    while True:
        counts = contact_counts(n, i, j, wall_particle, active)
        rattlers = active & (counts < min_contacts)
        if not rattlers.any():
            return active, counts
        active &= ~rattlers


def isostatic_ratio(n: int, i, j, wall_particle, active=None) -> float:
    """N_c / (3 N_nr) of the network left after rattler removal: its contacts (pairs between two of its
    particles, and wall contacts) over its force-balance equations. Frictionless spheres jam isostatic, at 1;
    the walls are imposed, so a wall contact is an unknown and adds no equation. NaN when no particle is left.
    (i, j, wall_particle: the contacts to count, e.g. the non-zero ones; active: their non_rattlers mask, if
    already known.)"""
    i, j = np.asarray(i, np.int64), np.asarray(j, np.int64)
    wall_particle = np.asarray(wall_particle, np.int64)
    if active is None:
        active, _ = non_rattlers(n, i, j, wall_particle)
    kept = int(active.sum())
    if kept == 0:
        return float("nan")
    contacts = np.count_nonzero(active[i] & active[j]) + np.count_nonzero(active[wall_particle])
    return float(contacts) / (3.0 * kept)


def contacts_per_particle(radii, pairs: dict, walls: dict, eps_tol: float) -> float:
    """Non-zero contacts per particle over the whole bed: a pair counts at both ends, a wall contact once
    (the criteria of nonzero_pairs and nonzero_walls; no bulk selection, rattlers kept)."""
    radii = np.asarray(radii, float)
    if radii.size == 0:
        return float("nan")
    pp, pw = nonzero_pairs(pairs, radii, eps_tol), nonzero_walls(walls, radii, eps_tol)
    return float(2 * np.count_nonzero(pp) + np.count_nonzero(pw)) / radii.size


@dataclass
class Coordination:
    n_bulk: int
    z: float                       # mean non-zero contacts per bulk particle (NaN with no bulk particles)
    n_bulk_non_rattlers: int
    z_non_rattlers: float          # mean over bulk non-rattlers, counting contacts among non-rattlers
    n_rattlers: int                # over the whole bed
    n_pp_nonzero: int
    n_pw_nonzero: int
    isostatic_ratio: float         # N_c / (3 N_nr) of the rattler-free network, walls included (1: isostatic)


def coordination(positions, radii, pairs: dict, walls: dict, die_radius: float, lower_z: float,
                 upper_z: float, eps_tol: float, gap: float) -> Coordination:
    radii = np.asarray(radii, float)
    n = radii.size
    pp = nonzero_pairs(pairs, radii, eps_tol)
    pw = nonzero_walls(walls, radii, eps_tol)
    i, j, wp = pairs["i"][pp], pairs["j"][pp], walls["particle"][pw]
    bulk = bulk_mask(positions, die_radius, lower_z, upper_z, gap)
    counts = contact_counts(n, i, j, wp)
    active, active_counts = non_rattlers(n, i, j, wp)
    kept = bulk & active
    return Coordination(
        n_bulk=int(bulk.sum()),
        z=float(counts[bulk].mean()) if bulk.any() else float("nan"),
        n_bulk_non_rattlers=int(kept.sum()),
        z_non_rattlers=float(active_counts[kept].mean()) if kept.any() else float("nan"),
        n_rattlers=int(n - active.sum()),
        n_pp_nonzero=int(pp.sum()),
        n_pw_nonzero=int(pw.sum()),
        isostatic_ratio=isostatic_ratio(n, i, j, wp, active),
    )
