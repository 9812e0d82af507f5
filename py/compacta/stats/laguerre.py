"""Laguerre (power, radical Voronoi) cells of a die state: local density, pores and the local law's limit.

    cells = compacta.stats.LaguerreCells().compute(state)    # a State, or positions/radii/die keywords
    cells.volume, cells.local_density, cells.pore_radius     # numpy arrays
    laguerre.summary(cells, bulk=state.bulk)                 # the JSON block of compacta analyze

The cells come from the CGAL regular triangulation of the centres weighted by R^2 (pkg/topology/
LaguerreCells.hpp), bounded exactly by the punch planes and by the die wall faceted with `facets` sides.
Formulas and conventions: doc/statistics.md, "Laguerre cells".
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats as sps

from ..compiled import require_engine

DEFAULT_FACETS = 1024
DEFAULT_PROFILE_BINS = 12
# Voronoi cell volumes of a 3D Poisson point process: variance / mean^2 = 0.1790, so k = 5.586 (the
# reference the tests check; Aste & Di Matteo, Phys. Rev. E 77, 021309 (2008) quote 5.586).
POISSON_VORONOI_K = 5.586


class LaguerreCells:
    """Compute object in freud's style: configure, `compute(...)`, then read the arrays.

    After compute: volume (cell volume V_i), ball_volume (V_i^in: sphere i inside its own cell, which in a
    power diagram is the union of all spheres within the cell), centroid (n, 3), hidden (no cell: the weights
    hide the sphere, or its power cell lies beyond a wall), local_density (V_i^in / V_i, NaN for a hidden sphere), sphere_volume (4/3 pi R_i^3),
    displaced_volume (sphere material outside its own cell: overlap caps and wall caps, V_sphere - V^in),
    free_volume (cell volume not filled, V_i - V^in), violates (displaced > free, i.e. V_sphere > V_i),
    neighbours (i, j, area) of the shared faces (each once, i < j; in a periodic box a face with a sphere's
    own image is i == j and is left out), wall_area (n, 3: lower punch, upper punch, die wall; zero in a box), pore_power / pore_radius / pore_centre (the orthospheres of the weighted Delaunay tetrahedra
    inside the die; pore_radius is sqrt(power) of those with positive power; pore_hole the radius of the
    largest sphere about the orthocentre that overlaps none of the four spheres, where positive), die_volume,
    seconds."""

    def __init__(self, facets: int = DEFAULT_FACETS):
        if isinstance(facets, bool) or not isinstance(facets, (int, np.integer)) or not 8 <= facets <= 1 << 20:
            raise ValueError(f"facets must be an integer in [8, 1048576], got {facets!r}")
        self.facets = int(facets)
        self._computed = False

    def compute(self, state=None, *, positions=None, radii=None, die_radius=None, lower_z=None, upper_z=None,
                box=None):
        """Cells of a State (compacta.inspection) or of explicit arrays, in a die (die_radius, lower_z,
        upper_z; axis x = y = 0) or in the periodic cell [0, box) (box = (Lx, Ly, Lz)); returns self."""
        _compacta = require_engine()
        if state is not None:
            positions, radii = state.positions, state.radii
            die_radius, lower_z, upper_z = state.die_radius, state.lower_z, state.upper_z
        die = {"die_radius": die_radius, "lower_z": lower_z, "upper_z": upper_z}
        if box is not None and any(v is not None for v in die.values()):
            raise ValueError("LaguerreCells.compute: give a die (die_radius, lower_z, upper_z) or a periodic box, "
                             "not both")
        for name, value in [("positions", positions), ("radii", radii)] + ([] if box is not None else list(die.items())):
            if value is None:
                raise ValueError(f"LaguerreCells.compute needs a state or {name}")
        positions = np.ascontiguousarray(positions, float)
        radii = np.ascontiguousarray(radii, float).reshape(-1)
        if positions.ndim != 2 or positions.shape[1] != 3 or positions.shape[0] != radii.size:
            raise ValueError(f"positions must have shape (N, 3) with N = {radii.size} radii, got {positions.shape}")
        if box is not None:
            box = np.asarray(box, float).reshape(-1)
            if box.size != 3:
                raise ValueError(f"box must hold three lengths, got {box.size}")
            raw = _compacta.laguerre_cells_periodic(positions, radii, box.tolist())
            self.die_radius = self.lower_z = self.upper_z = None
        else:
            raw = _compacta.laguerre_cells(positions, radii, float(die_radius), float(lower_z), float(upper_z),
                                           self.facets)
            self.die_radius, self.lower_z, self.upper_z = float(die_radius), float(lower_z), float(upper_z)
        self.box = box
        self._raw = raw
        self.positions, self.radii = positions, radii
        self.volume = raw["volume"]
        self.ball_volume = raw["ball_volume"]
        self.centroid = raw["centroid"]
        self.hidden = raw["hidden"].astype(bool)
        self.die_volume = float(raw["die_volume"])
        self.seconds = {"triangulation": float(raw["triangulation_seconds"]), "cells": float(raw["cell_seconds"])}
        self._faces()
        self._pores()
        self._computed = True
        return self

    def _faces(self):
        _compacta = require_engine()
        start, label, area = self._raw["face_start"], self._raw["face_label"], self._raw["face_area"]
        owner = np.repeat(np.arange(self.radii.size), np.diff(start))
        pair = label >= 0
        # each shared face is seen from both cells; keep the side i < j (the areas agree to round-off)
        keep = pair & (owner < label)
        self.neighbours = {"i": owner[keep], "j": label[keep], "area": area[keep]}
        self.wall_area = np.zeros((self.radii.size, 3))
        # the face labels of the walls are LaguerreCells.hpp's, in wall_area's column order
        walls = (_compacta.LAGUERRE_LOWER_PUNCH, _compacta.LAGUERRE_UPPER_PUNCH, _compacta.LAGUERRE_DIE_WALL)
        for column, code in enumerate(walls):
            on = label == code
            self.wall_area[:, column] = np.bincount(owner[on], area[on], minlength=self.radii.size)
        self.face_count = np.diff(start)

    def _pores(self):
        power, hole = self._raw["pore_power"], self._raw["pore_hole"]
        self.pore_centre = self._raw["pore_centre"]
        self.pore_power = power
        self.pore_radius = np.sqrt(power[power > 0])
        self.pore_hole = hole[hole > 0]
        self.pore_hole_centre = self.pore_centre[hole > 0]  # the orthocentres of pore_hole's open pores

    def _need(self):
        if not self._computed:
            raise RuntimeError("LaguerreCells: call compute(...) first")

    @property
    def sphere_volume(self) -> np.ndarray:
        return 4.0 / 3.0 * math.pi * self.radii ** 3

    @property
    def local_density(self) -> np.ndarray:
        self._need()
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.hidden, np.nan, self.ball_volume / self.volume)

    @property
    def displaced_volume(self) -> np.ndarray:
        self._need()
        return self.sphere_volume - self.ball_volume

    @property
    def free_volume(self) -> np.ndarray:
        self._need()
        return self.volume - self.ball_volume

    @property
    def violates(self) -> np.ndarray:
        """The material pushed out of the cell exceeds the room left in it: V_sphere > V_cell."""
        self._need()
        return ~self.hidden & (self.displaced_volume > self.free_volume)


def _quantiles(values: np.ndarray) -> dict:
    if values.size == 0:
        return {"n": 0, "mean": None, "std": None, "min": None, "p05": None, "median": None, "p95": None,
                "max": None}
    q = np.quantile(values, [0.05, 0.5, 0.95])
    return {"n": int(values.size), "mean": float(values.mean()), "std": float(values.std()),
            "min": float(values.min()), "p05": float(q[0]), "median": float(q[1]), "p95": float(q[2]),
            "max": float(values.max())}


def density_profiles(cells: LaguerreCells, bins: int = DEFAULT_PROFILE_BINS) -> dict:
    """Axial (bins in z between the punches) and radial (bins of equal area out to the die radius) profiles:
    in each bin, sum V^in / sum V over the cells whose centroid lies in it. A cell is binned whole, so a
    profile is smoothed over a cell's size (about one diameter)."""
    cells._need()
    if cells.box is not None:
        raise ValueError("density profiles are of a die (the cells were computed in a periodic box)")
    if not (isinstance(bins, (int, np.integer)) and bins >= 1):
        raise ValueError(f"bins must be a positive integer, got {bins!r}")
    c = cells.centroid
    z_edges = np.linspace(cells.lower_z, cells.upper_z, bins + 1)
    r_edges = cells.die_radius * np.sqrt(np.linspace(0.0, 1.0, bins + 1))
    out = {}
    for name, coordinate, edges in (("axial", c[:, 2], z_edges), ("radial", np.hypot(c[:, 0], c[:, 1]), r_edges)):
        which = np.clip(np.searchsorted(edges, coordinate, side="right") - 1, 0, bins - 1)
        solid = np.bincount(which, cells.ball_volume, minlength=bins)
        total = np.bincount(which, cells.volume, minlength=bins)
        with np.errstate(invalid="ignore", divide="ignore"):
            density = np.where(total > 0, solid / total, np.nan)
        out[name] = {"edges": edges.tolist(), "centres": (0.5 * (edges[1:] + edges[:-1])).tolist(),
                     "density": [None if not np.isfinite(v) else float(v) for v in density],
                     "cells": np.bincount(which, minlength=bins).tolist()}
    return out


def fit_kgamma(volumes, v_min: float | None = 0.0) -> dict:
    """The k-Gamma form of Aste & Di Matteo for cell volumes V > v_min, in the reduced variable
    x = (V - v_min) / (<V> - v_min): P(x) = k^k x^(k-1) e^(-k x) / Gamma(k).

    k_moments = (<V> - v_min)^2 / var(V) (their estimator); k_mle the maximum-likelihood shape of a Gamma with
    location v_min (scipy.stats.gamma.fit); v_min=None fits v_min too (three-parameter maximum likelihood).
    Goodness of fit: the Kolmogorov-Smirnov distance of the sample from the fitted form and its p-value
    (optimistic: the parameters were fitted on the same sample)."""
    v = np.asarray(volumes, float)
    v = v[np.isfinite(v)]
    if v.size < 10:
        raise ValueError(f"a k-Gamma fit needs at least 10 cell volumes, got {v.size}")
    mean = v.mean()
    if v_min is None:
        # in units of the mean, so the optimiser sees numbers of order one
        _, loc, _ = sps.gamma.fit(v / mean)
        v_min = min(loc * mean, v.min() * (1 - 1e-9))
    elif not np.all(v > v_min):
        raise ValueError(f"every cell volume must exceed v_min = {v_min:g} (smallest {v.min():g})")
    k_moments = (mean - v_min) ** 2 / v.var()
    x = (v - v_min) / (mean - v_min)
    k_mle, _, scale = sps.gamma.fit(x, floc=0.0)
    ks = sps.kstest(x, "gamma", args=(k_mle, 0.0, scale))
    return {"n": int(v.size), "v_min": float(v_min), "mean_volume": float(mean), "k_moments": float(k_moments),
            "k_mle": float(k_mle), "scale_mle": float(scale), "ks_statistic": float(ks.statistic),
            "ks_p_value": float(ks.pvalue)}


# The regular dodecahedron circumscribed about a sphere of radius R, the smallest Voronoi cell of equal hard
# spheres: V = (15 + 7 sqrt 5)/4 a^3 with edge a = 2 R / sqrt((25 + 11 sqrt 5)/10) (5.5503 R^3); Aste and Di
# Matteo's v_min.
DODECAHEDRON_OVER_R3 = (15 + 7 * math.sqrt(5)) / 4 * (2 / math.sqrt((25 + 11 * math.sqrt(5)) / 10)) ** 3


def volume_fits(volumes, mean_radius: float) -> dict:
    """Both k-Gamma fits of (bulk) cell volumes: v_min at the dodecahedron of the mean radius (hard-sphere
    packings; an error when a cell is smaller, as overlapping spheres make them) and v_min fitted."""
    out = {}
    for name, v_min in (("dodecahedron", DODECAHEDRON_OVER_R3 * mean_radius ** 3), ("free_v_min", None)):
        try:
            fit = fit_kgamma(volumes, v_min)
            fit["v_min_over_R3"] = fit["v_min"] / mean_radius ** 3
            fit["mean_volume_over_R3"] = fit["mean_volume"] / mean_radius ** 3
            out[name] = fit
        except ValueError as err:
            out[name] = {"error": str(err)}
    return out


def summary(cells: LaguerreCells, bulk: np.ndarray | None = None, bins: int = DEFAULT_PROFILE_BINS) -> dict:
    """The per-state JSON block: tiling check, local density in the bulk and near the walls, profiles, the
    k-Gamma fit of the bulk cell volumes, the pore sizes and the local-law check."""
    cells._need()
    n = cells.radii.size
    bulk = np.ones(n, bool) if bulk is None else np.asarray(bulk, bool)
    visible = ~cells.hidden
    phi = cells.local_density
    mean_radius = float(cells.radii.mean()) if n else float("nan")
    out = {"facets": cells.facets, "die_volume": cells.die_volume,
           "tiling_error": float(cells.volume.sum() / cells.die_volume - 1.0) if n else None,
           "solid_fraction": float(cells.ball_volume.sum() / cells.die_volume) if n else None,
           "hidden": int(cells.hidden.sum()),
           "local_density": {"bulk": _quantiles(phi[bulk & visible]), "near_wall": _quantiles(phi[~bulk & visible])},
           "profiles": density_profiles(cells, bins) if cells.box is None else None,
           "seconds": cells.seconds}
    out["zones"] = zones(cells, bulk)
    out["volume_fit"] = volume_fits(cells.volume[bulk & visible], mean_radius)
    hole = cells.pore_hole
    out["pores"] = {"tetrahedra_in_die": int(cells.pore_power.size), "open": int(hole.size),
                    "hole_radius_over_R": _quantiles(hole / mean_radius),
                    "orthoradius_over_R": _quantiles(cells.pore_radius / mean_radius)}
    violates = cells.violates
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = cells.displaced_volume / cells.free_volume
    out["local_law"] = {
        "violating_fraction": float(violates[visible].mean()) if visible.any() else None,
        "violating_fraction_bulk": float(violates[bulk & visible].mean()) if (bulk & visible).any() else None,
        "displaced_over_sphere_mean": float((cells.displaced_volume / cells.sphere_volume)[visible].mean())
        if visible.any() else None,
        "displaced_over_free_median": float(np.median(ratio[visible])) if visible.any() else None,
    }
    return out


def zones(cells: LaguerreCells, bulk: np.ndarray) -> dict:
    """The bed's density split between the bulk and the wall zone, which the cells tile exactly:
    bulk_share f_b (the bulk cells' share of the cells' volume), bulk_density rho_b and wall_density rho_w
    (each zone's sphere volume over its cells' volume), so that f_b rho_b + (1 - f_b) rho_w is the nominal
    density of the cells' die (sum of 4/3 pi R^3 over its volume). A sphere counts whole in its own cell's zone,
    as the nominal density rho counts it whole in the die: past the onset, where spheres overlap, rho_b and
    rho_w are nominal densities like rho, not solid fractions. A hidden sphere (no cell) counts in its zone
    with its volume. None for a zone without cells (the wall zone of a periodic box)."""
    cells._need()
    bulk = np.asarray(bulk, bool)
    total = float(cells.volume.sum())

    def density(region):
        volume = float(cells.volume[region].sum())
        return float(cells.sphere_volume[region].sum()) / volume if volume > 0 else None
    return {"bulk_share": float(cells.volume[bulk].sum()) / total if total > 0 else None,
            "bulk_density": density(bulk), "wall_density": density(~bulk)}


def headline(block: dict) -> dict:
    """The scalars of one state's block (summary's, with the record and rho that compacta analyze adds) that
    the tables show: solid fraction, mean local density in the bulk and near the walls, the zones' densities
    and the bulk's share (zones), the violating fraction, k of the bulk cell volumes with v_min fitted and that
    fit's KS distance, the median pore hole radius / R.
    A block whose cells could not be made gives its record, rho and error."""
    head = {"record": block.get("record"), "rho": block.get("rho")}
    if "error" in block:
        return {**head, "error": block["error"]}
    phi = block.get("local_density", {})
    fit = block.get("volume_fit", {}).get("free_v_min", {})
    return {**head, "solid_fraction": block.get("solid_fraction"),
            "local_density_bulk": phi.get("bulk", {}).get("mean"),
            "local_density_near_wall": phi.get("near_wall", {}).get("mean"),
            **{key: block.get("zones", {}).get(key) for key in ("bulk_share", "bulk_density", "wall_density")},
            "violating_fraction": block.get("local_law", {}).get("violating_fraction"),
            "k_free_v_min": fit.get("k_mle"), "k_free_v_min_ks": fit.get("ks_statistic"),
            "pore_hole_median_over_R": block.get("pores", {}).get("hole_radius_over_R", {}).get("median")}


def plot_samples(cells: LaguerreCells, bulk: np.ndarray) -> dict:
    """What the figures of laguerre_plots.py need from one state beyond its summary block (which holds the
    profiles): local densities, reduced bulk volumes, pore radii over the mean radius, and the displaced/free
    volumes per particle."""
    visible = ~cells.hidden
    bulk = np.asarray(bulk, bool)
    volumes = cells.volume[bulk & visible]
    mean_radius = float(cells.radii.mean())
    return {"local_density_bulk": cells.local_density[bulk & visible],
            "local_density_near_wall": cells.local_density[~bulk & visible],
            "reduced_volume": volumes / volumes.mean() if volumes.size else volumes,
            "pore_hole": cells.pore_hole / mean_radius,
            "displaced": (cells.displaced_volume / cells.sphere_volume)[visible],
            "free": (cells.free_volume / cells.sphere_volume)[visible]}


DEFINITIONS = {
    "cells": "Laguerre (power) cells of the centres weighted by R^2, bounded by the punch planes and the die wall "
             "faceted with `facets` sides (they tile the prism of volume die_volume)",
    "local_density": "volume of the sphere inside its own cell over the cell volume (the union of the spheres "
                     "within the cell: overlaps are counted once)",
    "solid_fraction": "sum of the spheres inside their cells over die_volume (the union of the spheres in the die)",
    "zones": "the bed's nominal density split exactly between the bulk (the region of Z) and the wall zone: "
             "bulk_share = bulk cells' volume / all cells' volume; bulk_density, wall_density = the zone's "
             "sphere volumes 4/3 pi R^3 over its cells' volume (a sphere counts whole in its cell's zone)",
    "volume_fit": "k-Gamma form of the bulk cell volumes, x = (V - v_min)/(<V> - v_min): v_min at the "
                  "dodecahedron 5.5503 R^3 (dodecahedron) or fitted (free_v_min); k_moments = (<V> - v_min)^2 / "
                  "var V, k_mle maximum likelihood, KS distance and p-value",
    "pores": "orthocentres of the weighted Delaunay tetrahedra in the die; hole radius: the largest sphere about "
             "the orthocentre overlapping none of the tetrahedron's four spheres (open: positive); orthoradius "
             "sqrt(|c - x_i|^2 - R_i^2)",
    "local_law": "a particle violates when the material its overlaps push out of its cell exceeds the room left "
                 "in the cell: V_sphere - V_in > V_cell - V_in, i.e. V_sphere > V_cell",
}
