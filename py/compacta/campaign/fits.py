"""The fits across m of the study (SPEC 1, 5):

    beta(m) = beta_inf + (beta_1 - beta_inf) / m
    K(m)    = K_1^(1/m) K_inf^(1 - 1/m),   i.e.  ln K = (1/m) ln K_1 + (1 - 1/m) ln K_inf

Both are linear in their parameters, fitted by scipy.optimize.curve_fit weighted by each run's 95 % interval
(sigma_i = interval width / (2 x 1.96); for K in ln K, from the interval's ends in ln K). Runs whose interval
is missing or open are left out (listed under "excluded"). absolute_sigma=False: the covariance is scaled by
chi2/dof, because the scatter of a run against its neighbours in m (the compaction path differs from run to
run, doc/accuracy_seeds.md) is larger than the fit intervals of one run; the parameter intervals are then
t-intervals with n - 2 degrees of freedom. Fewer than three runs: the curve passes through them and has no
interval.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize, stats

Z95 = 1.959963984540054


def _beta_model(m, beta_inf, beta_1):
    return beta_inf + (beta_1 - beta_inf) / m


def _log_k_model(m, ln_k1, ln_kinf):
    return ln_k1 / m + (1 - 1 / m) * ln_kinf


def _points(rows, key, log: bool):
    """(m, y, sigma, excluded names) of the rows whose estimate `key` has a closed interval."""
    ms, ys, sigmas, excluded = [], [], [], []
    for row in rows:
        est = row.get(key)
        value = est.get("value") if est else None
        low, high = (est.get("ci95") or [None, None]) if est else (None, None)
        usable = value is not None and low is not None and high is not None and high > low
        if usable and log:
            usable = value > 0 and low > 0
        if not usable:
            excluded.append(row["name"])
            continue
        ms.append(row["m"])
        if log:
            ys.append(math.log(value))
            sigmas.append((math.log(high) - math.log(low)) / (2 * Z95))
        else:
            ys.append(value)
            sigmas.append((high - low) / (2 * Z95))
    return np.array(ms, float), np.array(ys, float), np.array(sigmas, float), excluded


def _fit(model, m, y, sigma):
    if m.size < 2 or np.unique(m).size < 2:
        return None
    p0 = [y[np.argmax(m)], y[np.argmin(m)]]
    params, cov = optimize.curve_fit(model, m, y, p0=p0, sigma=sigma, absolute_sigma=False)
    residual = (y - model(m, *params)) / sigma
    dof = m.size - 2
    if dof > 0:
        half = stats.t.ppf(0.975, dof) * np.sqrt(np.diag(cov))
        intervals = [[p - h, p + h] for p, h in zip(params, half)]
    else:
        intervals = [[None, None], [None, None]]
    chi2 = float(residual @ residual)
    return params, intervals, {"n": int(m.size), "dof": dof, "chi2": chi2,
                               "chi2_per_dof": chi2 / dof if dof > 0 else None}


def _est(value, interval, transform=lambda v: v):
    return {"value": transform(value), "ci95": [None if v is None else transform(v) for v in interval]}


def fit_beta(rows) -> dict:
    m, y, sigma, excluded = _points(rows, "beta", log=False)
    out = _fit(_beta_model, m, y, sigma)
    if out is None:
        return {"error": f"needs runs at two or more m with closed beta intervals (has {m.size})",
                "excluded": excluded}
    params, intervals, quality = out
    return {"model": "beta(m) = beta_inf + (beta_1 - beta_inf)/m",
            "beta_inf": _est(params[0], intervals[0]), "beta_1": _est(params[1], intervals[1]),
            **quality, "excluded": excluded}


def fit_k(rows, key: str = "K") -> dict:
    """K (Pa) or K_over_kappa: the same fit, in ln K."""
    m, y, sigma, excluded = _points(rows, key, log=True)
    out = _fit(_log_k_model, m, y, sigma)
    if out is None:
        return {"error": f"needs runs at two or more m with closed {key} intervals (has {m.size})",
                "excluded": excluded}
    params, intervals, quality = out
    return {"model": f"{key}(m) = {key}_1^(1/m) {key}_inf^(1 - 1/m), fitted in ln {key}",
            f"{key}_1": _est(params[0], intervals[0], math.exp), f"{key}_inf": _est(params[1], intervals[1], math.exp),
            **quality, "excluded": excluded}


def beta_curve(fit: dict, m):
    return _beta_model(np.asarray(m, float), fit["beta_inf"]["value"], fit["beta_1"]["value"])


def k_curve(fit: dict, m, key: str = "K"):
    return np.exp(_log_k_model(np.asarray(m, float), math.log(fit[f"{key}_1"]["value"]),
                               math.log(fit[f"{key}_inf"]["value"])))
