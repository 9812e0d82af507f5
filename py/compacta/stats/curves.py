"""A compaction curve (a quantity against relative density, one value per recorded state) read at other
densities: how runs with different increments, solvers or engines are compared at the same density."""
from __future__ import annotations

import numpy as np


def interpolate_curve(rho, values, at, *, outside: str = "nan", snap: float = 0.0, log: bool = False):
    """values(rho) at the densities `at`, piecewise linear between the recorded states.

    States whose rho or value is not finite are dropped first. outside="nan" gives nan beyond the recorded
    densities, outside="clamp" the end values. snap: a density within snap of the last recorded one is read
    as that state (a run ends at rho_max up to the punch's rounding). log: geometric between two positive
    values (a pressure that rises by decades between two states), linear where either is not positive.
    Returns an array shaped like `at` (a float for a scalar)."""
    if outside not in ("nan", "clamp"):
        raise ValueError(f"outside must be 'nan' or 'clamp', got {outside!r}")
    rho, values = np.asarray(rho, float).ravel(), np.asarray(values, float).ravel()
    if rho.shape != values.shape:
        raise ValueError(f"rho and values differ in length ({rho.size} and {values.size})")
    at_arr = np.asarray(at, float)
    ok = np.isfinite(rho) & np.isfinite(values)
    rho, values = rho[ok], values[ok]
    if rho.size == 0:
        out = np.full(at_arr.shape, np.nan)
        return out if out.ndim else float(out)
    order = np.argsort(rho, kind="stable")
    rho, values = rho[order], values[order]
    if snap > 0:
        at_arr = np.where(np.abs(at_arr - rho[-1]) < snap, rho[-1], at_arr)
    if log and rho.size > 1:
        k = np.clip(np.searchsorted(rho, at_arr, side="right") - 1, 0, rho.size - 2)
        a, b, va, vb = rho[k], rho[k + 1], values[k], values[k + 1]
        width = np.where(b > a, b - a, 1.0)
        t = np.where(b > a, np.clip((at_arr - a) / width, 0.0, 1.0), 0.0)
        positive = (va > 0) & (vb > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            geometric = np.exp(np.log(np.where(positive, va, 1.0)) +
                               t * (np.log(np.where(positive, vb, 1.0)) - np.log(np.where(positive, va, 1.0))))
        out = np.where(positive, geometric, va + t * (vb - va))
    else:
        out = np.interp(at_arr, rho, values)
    if outside == "nan":
        out = np.where((at_arr < rho[0]) | (at_arr > rho[-1]), np.nan, out)
    out = np.asarray(out, float)
    return out if out.ndim else float(out)
