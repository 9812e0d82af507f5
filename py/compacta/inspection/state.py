"""State: one converged state of a bed (a record of a recording or a live scene) with views and selections.

>>> import os, sys, tempfile
>>> import compacta
>>> sys.path.insert(0, os.path.join(os.path.dirname(compacta.__file__), "..", "..", "tests", "python"))
>>> from synthetic_recording import make_compaction      # a recording with known statistics
>>> path = make_compaction(os.path.join(tempfile.mkdtemp(), "run.h5"), n_records=5, height_radii=12.0)
>>> rec = compacta.open(path)
>>> s = rec.at(rho=0.8)                    # the record nearest that density
>>> round(s.rho, 4), s.record
(0.7775, 3)
>>> s.pairs.force.shape == (len(s.pairs),) and s.particles.position.shape == (s.n, 3)
True
>>> bulk = s.particles[s.bulk]             # a mask over particles gives a smaller view
>>> len(bulk) + len(s.particles[s.near_wall]) == s.n
True
>>> bool((s.pairs[s.strong].force > s.pairs[s.pairs.nonzero].force.mean()).all())
True
>>> int(s.rattlers.sum()) == s.n_rattlers
True
>>> rec.close()
"""
from __future__ import annotations

from functools import cached_property

import numpy as np

from ..stats import coordination, structure
from ..stats.laguerre import LaguerreCells
from .text import state_summary
from .views import Pairs, Particles, WallContacts

from ..stats.coordination import DEFAULT_EPS_TOL, DEFAULT_GAP_IN_RADII  # noqa: F401 (re-exported)


def _observable(name: str, doc: str) -> property:
    """One of the state's observables as a float; NaN when its observables lack it."""
    return property(lambda self: float(self.observables.get(name, np.nan)), doc=doc + " NaN if not recorded.")


class State:
    """A converged state: particles, pair contacts and wall contacts as numpy views, with selections.

    Selections are boolean masks: `bulk` and `near_wall` over particles (compacta.stats.coordination's
    bulk: centre at least gap_in_radii R from every wall), `rattlers` over particles (fewer than 4
    non-zero contacts, removed iteratively), `strong` over pair contacts (force above the mean non-zero
    pair force). eps_tol decides which contacts are non-zero (gamma / (R_i + R_j) > eps_tol)."""

    def __init__(self, positions, radii, pairs: dict, walls: dict, *, observables: dict, wall_names,
                 die_radius: float, lower_z: float, upper_z: float, step: int, record: int | None = None,
                 label: str = "", eps_tol: float = DEFAULT_EPS_TOL, gap_in_radii: float = DEFAULT_GAP_IN_RADII):
        self.positions = np.asarray(positions, float).reshape(-1, 3)
        self.radii = np.asarray(radii, float).reshape(-1)
        if self.radii.size != self.positions.shape[0]:
            raise ValueError(f"{self.positions.shape[0]} positions but {self.radii.size} radii")
        self.pair_table = {k: np.asarray(v) for k, v in pairs.items()}
        self.wall_table = {k: np.asarray(v) for k, v in walls.items()}
        self.observables = dict(observables)
        self.wall_names = list(wall_names)
        self.die_radius = float(die_radius)
        self.lower_z = float(lower_z)
        self.upper_z = float(upper_z)
        self.step = int(step)
        self.record = record
        self.label = label or (f"record {record} (step {step})" if record is not None else f"step {step}")
        if not eps_tol >= 0:
            raise ValueError(f"eps_tol must be >= 0, got {eps_tol}")
        if not gap_in_radii >= 0:
            raise ValueError(f"gap_in_radii must be >= 0, got {gap_in_radii}")
        self.eps_tol = float(eps_tol)
        self.gap = float(gap_in_radii) * (float(self.radii.mean()) if self.radii.size else 0.0)

    # ---- scalars
    @property
    def n(self) -> int:
        return int(self.radii.size)

    rho = _observable("density", "Relative density of the state.")
    sigma_upper = _observable("sigma_upper", "Axial stress on the upper punch (Pa).")
    sigma_lower = _observable("sigma_lower", "Axial stress on the lower punch (Pa).")
    die_pressure = _observable("die_pressure", "Mean radial pressure on the die wall (Pa).")

    # ---- views
    @property
    def particles(self):
        return Particles(self)

    @property
    def pairs(self):
        return Pairs(self)

    @property
    def walls(self):
        return WallContacts(self)

    # ---- contact bookkeeping (computed once)
    @cached_property
    def nonzero_pairs(self) -> np.ndarray:
        return coordination.nonzero_pairs(self.pair_table, self.radii, self.eps_tol)

    @cached_property
    def nonzero_walls(self) -> np.ndarray:
        return coordination.nonzero_walls(self.wall_table, self.radii, self.eps_tol)

    @cached_property
    def per_particle(self) -> dict:
        n = self.n
        p, w = self.pair_table, self.wall_table
        i, j = p["i"].astype(np.int64), p["j"].astype(np.int64)
        wp = w["particle"].astype(np.int64)
        nz, nzw = self.nonzero_pairs, self.nonzero_walls
        contacts = coordination.contact_counts(n, i[nz], j[nz], wp[nzw])

        def summed(values, wall_values):
            return (np.bincount(i, values, minlength=n) + np.bincount(j, values, minlength=n)
                    + np.bincount(wp, wall_values, minlength=n))

        # pair force on j is +f n (n points from i to j), on i -f n; a wall pushes along its normal
        pair_f = p["force"][:, None] * p["normal"].reshape(-1, 3)
        wall_f = w["force"][:, None] * w["normal"].reshape(-1, 3)
        net = np.zeros((n, 3))
        for axis in range(3):
            net[:, axis] = (np.bincount(j, pair_f[:, axis], minlength=n) - np.bincount(i, pair_f[:, axis], minlength=n)
                            + np.bincount(wp, wall_f[:, axis], minlength=n))
        return {"contacts": contacts, "overlap_sum": summed(p["overlap"], w["overlap"]),
                "force_sum": summed(p["force"], w["force"]), "net_force": net}

    @cached_property
    def _non_rattlers(self):
        p, w = self.pair_table, self.wall_table
        nz, nzw = self.nonzero_pairs, self.nonzero_walls
        return coordination.non_rattlers(self.n, p["i"][nz], p["j"][nz], w["particle"][nzw])

    # ---- selections
    @cached_property
    def bulk(self) -> np.ndarray:
        """Particles whose centre is at least `gap` from the die wall and both punches."""
        return coordination.bulk_mask(self.positions, self.die_radius, self.lower_z, self.upper_z, self.gap)

    @property
    def near_wall(self) -> np.ndarray:
        """Particles within `gap` of a wall (the complement of bulk)."""
        return ~self.bulk

    @property
    def rattlers(self) -> np.ndarray:
        """Particles removed by the iterative rattler rule (fewer than 4 non-zero contacts)."""
        return ~self._non_rattlers[0]

    @property
    def strong(self) -> np.ndarray:
        """Pair contacts whose force exceeds the mean force of the non-zero pair contacts."""
        force = self.pair_table["force"]
        nz = self.nonzero_pairs
        if not nz.any():
            return np.zeros(force.size, bool)
        return nz & (force > force[nz].mean())

    # ---- derived numbers
    @property
    def n_rattlers(self) -> int:
        return int(self.rattlers.sum())

    @property
    def z_bulk(self) -> float:
        """Mean number of non-zero contacts of bulk particles (NaN without bulk particles)."""
        bulk = self.bulk
        return float(self.per_particle["contacts"][bulk].mean()) if bulk.any() else float("nan")

    @cached_property
    def q6(self) -> np.ndarray:
        """Steinhardt q6 per particle over geometric neighbours (`|r_ij| < 1.2 (R_i + R_j)`), NaN for a
        particle without neighbours (compacta.stats.structure)."""
        if self.n < 2:
            return np.full(self.n, np.nan)
        neighbours = structure.cutoff_neighbours(self.positions, self.radii)
        if neighbours.i.size == 0:
            return np.full(self.n, np.nan)
        return structure.ql(structure.qlm(neighbours, 6))

    @cached_property
    def laguerre(self):
        """The Laguerre (power) cells of the state in its die (compacta.stats.laguerre.LaguerreCells, the wall
        faceted with 1024 sides): cell volumes, local density, pores."""
        if not self.die_radius > 0:
            raise ValueError(f"{self.label}: the Laguerre cells of a State need its die (no die radius here); for a "
                             "periodic cell use compacta.stats.LaguerreCells().compute(positions=..., radii=..., "
                             "box=...)")
        return LaguerreCells().compute(self)

    def __repr__(self):
        return state_summary(self)


PAIR_COLUMNS = ("i", "j", "overlap", "force", "contact_radius", "normal")
WALL_COLUMNS = ("particle", "wall", "delta", "overlap", "force", "contact_radius", "normal")


def _empty(columns) -> dict:
    return {c: np.zeros((0, 3)) if c == "normal" else np.zeros(0, np.int32 if c in ("i", "j", "particle", "wall")
                                                                  else float) for c in columns}


def state_of_record(rec, k: int, **options) -> State:
    """Record k of an open Recording as a State (negative k counts from the end)."""
    k = rec._index(k)
    obs = {name: float(values[k]) for name, values in rec.observables.items()}
    if "lower_punch_z" not in obs or "upper_punch_z" not in obs:
        raise ValueError(f"{rec.path}: the punch observables are missing (record the 'punch' field): the "
                         "bulk selection needs the punch heights")
    step = int(rec.steps[k]) if len(rec.steps) > k else k
    # a recording without the contacts or walls field still gives positions (and empty contact views)
    pairs = rec.pair_contacts(k) if "contacts/pair" in rec._file else _empty(PAIR_COLUMNS)
    walls = rec.wall_contacts(k) if "contacts/wall" in rec._file else _empty(WALL_COLUMNS)
    return State(rec.positions(k), rec.radii, pairs, walls, observables=obs,
                 wall_names=rec.wall_names, die_radius=float(rec.parameters.get("die_radius", 0.0)),
                 lower_z=obs["lower_punch_z"], upper_z=obs["upper_punch_z"], step=step, record=k,
                 label=f"record {k} of {len(rec)} (step {step})", **options)


def state_of_scene(scene, **options) -> State:
    """The current state of a live Scene (contacts as the last evaluation left them)."""
    die_radius = 0.0
    for wall in scene.walls:
        if wall["kind"] == "cylinder":
            die_radius = float(wall["radius"])
    try:
        obs = dict(scene.measure())
    except Exception:  # noqa: BLE001 - a scene without a die or a law has no die measures
        obs = {}
    positions = np.asarray(scene.positions).reshape(-1, 3)
    z = positions[:, 2] if positions.size else np.zeros(1)
    lower = obs.get("lower_punch_z", float(z.min()) - 1.0)
    upper = obs.get("upper_punch_z", float(z.max()) + 1.0)
    try:
        pairs, walls = scene.pair_contacts(), scene.wall_contacts()
    except ValueError:          # InputError: no contact law yet, so no contacts to evaluate
        pairs, walls = _empty(PAIR_COLUMNS), _empty(WALL_COLUMNS)
    return State(positions, scene.radii, pairs, walls, observables=obs,
                 wall_names=[w["name"] for w in scene.walls], die_radius=die_radius, lower_z=lower,
                 upper_z=upper, step=int(scene.step) - 1, label=_scene_label(scene), **options)


def _scene_label(scene) -> str:
    # Steps count from 0 (compaction.last_step): after k steps the scene shows the state of step k - 1.
    return f"scene after step {scene.step - 1}" if scene.step > 0 else "scene before its first step"
