"""Fabric: the directional distribution of contact normals about the die axis (SPEC section 5).

With `x = |n_z| = |cos theta|` (normals are sign-free, the die axis is a symmetry axis),
xi(theta) = (1/4pi) [1 + a_20 P_2(x) + a_40 P_4(x) + a_60 P_6(x)], and the density of x on [0, 1] is
p(x) = 4 pi xi = 1 + sum a_l0 P_l(x): equal bins in x are bins of equal solid angle, and p = 1 is isotropy.

- projection: a_l0 = (2l+1) <P_l(x)>, count- or force-weighted; interval from the standard error of the
  (weighted) mean, normal approximation (thousands of contacts).
- least squares: p(x) fitted to the histogram at order 1 (a_20), 2 (a_20, a_40) or 3 (a_20, a_40, a_60).
  The model is compared with the bin averages of p (Legendre antiderivatives, no bin-centre bias), weighted
  by the binomial-like variance of each bin; intervals are from the covariance, inflated by
  sqrt(chi2/dof) when the model misfits (chi2/dof > 1). chi2 and its p-value tell when an order is not
  enough.
"""
from __future__ import annotations

import numpy as np
from scipy import stats

from .estimate import Estimate

Z95 = 1.959963984540054
ORDERS = (1, 2, 3)
COEFFICIENTS = ("a20", "a40", "a60")


def legendre(x):
    """P_2, P_4, P_6 at x, shape (3, n)."""
    x = np.asarray(x, float)
    x2 = x * x
    return np.array([(3 * x2 - 1) / 2,
                     (35 * x2 * x2 - 30 * x2 + 3) / 8,
                     (231 * x2 ** 3 - 315 * x2 * x2 + 105 * x2 - 5) / 16])


def _legendre_antiderivative(x):
    x = np.asarray(x, float)
    return np.array([(x ** 3 - x) / 2,
                     (7 * x ** 5 - 10 * x ** 3 + 3 * x) / 8,
                     (33 * x ** 7 - 63 * x ** 5 + 35 * x ** 3 - 5 * x) / 16])


def density(x, coefficients):
    """p(x) = 4 pi xi = 1 + sum_l a_l0 P_l(x), for the first len(coefficients) even orders."""
    coefficients = np.asarray(coefficients, float)
    return 1.0 + coefficients @ legendre(x)[: coefficients.size]


def axial_cosine(normals):
    """`x = |n_z|` of unit normals (N, 3)."""
    normals = np.asarray(normals, float).reshape(-1, 3)
    return np.clip(np.abs(normals[:, 2]) / np.linalg.norm(normals, axis=1), 0.0, 1.0)


def _weights(x, weights):
    """Weights scaled to a largest of 1: only their ratios matter, and forces of a soft law (kappa = 1e-200 Pa)
    would underflow when squared."""
    if weights is None:
        return np.ones_like(x)
    w = np.asarray(weights, float)
    top = np.max(np.abs(w)) if w.size else 0.0
    return w / top if top > 0 and np.isfinite(top) else w


def projection(x, weights=None) -> dict:
    """a_l0 = (2l+1) <P_l(x)> with 95 % intervals, for l = 2, 4, 6."""
    x = np.asarray(x, float)
    w = _weights(x, weights)
    total = w.sum()
    out = {}
    for k, (name, p) in enumerate(zip(COEFFICIENTS, legendre(x))):
        degree = 2 * (k + 1)
        mean = np.sum(w * p) / total
        # linearised variance of a ratio estimator; equals var/n for equal weights
        se = np.sqrt(np.sum(w * w * (p - mean) ** 2)) / total
        value = (2 * degree + 1) * mean
        half = Z95 * (2 * degree + 1) * se
        out[name] = Estimate(value, (value - half, value + half))
    return out


def histogram(x, weights=None, bins: int = 18):
    """Histogram of p(x) in equal bins of x on [0, 1]: edges, density, standard error of each bin."""
    x = np.asarray(x, float)
    w = _weights(x, weights)
    edges = np.linspace(0.0, 1.0, bins + 1)
    width = np.diff(edges)
    total = w.sum()
    mass, _ = np.histogram(x, edges, weights=w)
    mass_sq, _ = np.histogram(x, edges, weights=w * w)
    counts, _ = np.histogram(x, edges)
    y = mass / (total * width)
    # an empty bin still carries the information "few here": give it the error of one average contact
    mass_sq = np.where(counts > 0, mass_sq, np.mean(w * w))
    sigma = np.sqrt(mass_sq) / (total * width)
    return edges, y, sigma


def fit_expansion(x, weights=None, order: int = 3, bins: int = 18) -> dict:
    """Weighted least-squares fit of 1 + sum_{l<=2 order} a_l0 P_l to the histogram of x."""
    if order not in ORDERS:
        raise ValueError(f"order must be 1, 2 or 3, got {order}")
    edges, y, sigma = histogram(x, weights, bins)
    width = np.diff(edges)
    anti = _legendre_antiderivative(edges)
    design = ((anti[:, 1:] - anti[:, :-1]) / width).T[:, :order]   # bin averages of P_l
    a = design / sigma[:, None]
    b = (y - 1.0) / sigma
    coef, *_ = np.linalg.lstsq(a, b, rcond=None)
    residual = b - a @ coef
    chi2 = float(residual @ residual)
    dof = bins - order
    scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
    covariance = np.linalg.inv(a.T @ a) * scale
    out = {}
    for k in range(order):
        half = Z95 * np.sqrt(covariance[k, k])
        out[COEFFICIENTS[k]] = Estimate(coef[k], (coef[k] - half, coef[k] + half))
    out["chi2"] = chi2
    out["dof"] = dof
    out["p_value"] = float(stats.chi2.sf(chi2, dof)) if dof > 0 else None
    return out


def fabric_summary(normals, forces, bins: int = 18) -> dict:
    """Projection and fits for all contacts and for strong ones (f > f_av), count- and force-weighted.

    Returns {"all"|"strong": {"count"|"force": {"n", "projection", "fit": {"order1".."order3"}}}} of
    Estimates and numbers; the caller turns it into JSON.
    """
    x = axial_cosine(normals)
    forces = np.asarray(forces, float)
    strong = forces > forces.mean() if forces.size else np.zeros(0, bool)
    out = {}
    for subset, mask in (("all", np.ones_like(strong)), ("strong", strong)):
        out[subset] = {}
        for weighting in ("count", "force"):
            xs = x[mask]
            w = None if weighting == "count" else forces[mask]
            entry = {"n": int(xs.size)}
            if xs.size >= 2 * bins:
                entry["projection"] = projection(xs, w)
                entry["fit"] = {f"order{o}": fit_expansion(xs, w, o, bins) for o in ORDERS}
            else:
                entry["error"] = f"too few contacts ({xs.size}) for a fabric estimate with {bins} bins"
            out[subset][weighting] = entry
    return out
