"""The fits across m of the study (SPEC 1, 5), per bed, with compacta.stats.jamming's campaign fits:

    beta(m) = beta_inf + (beta_1 - beta_inf) / m                  (fit_beta_of_m)
    K(m)    = K_1^(1/m) K_inf^(1 - 1/m), fitted in ln K           (fit_k_of_m; also for K/kappa)

Least squares (scipy.optimize.least_squares) weighted by each run's 95 % interval: the standard error of a
point is the interval's width / (2 x 1.96), for K of ln K from the interval's ends. The overall scale is
still estimated from the scatter (the runs need not follow the law within their own fit intervals: the
compaction path differs from run to run, studies/accuracy_seeds.md), and the parameters' 95 % intervals are
profile-likelihood intervals (doc/statistics.md). Runs whose interval is missing, open or empty are left
out and listed under "excluded"; fewer than three usable runs give {"error": ...}.
"""
from __future__ import annotations

import math

import numpy as np

from ..stats import jamming
from ..stats.lsq import FitError

Z95 = 1.959963984540054


def _points(rows, key, log: bool):
    """(m, value, standard error, excluded names) of the rows whose estimate `key` has a closed interval."""
    ms, values, errors, excluded = [], [], [], []
    for row in rows:
        est = row.get(key) or {}
        value = est.get("value")
        low, high = est.get("ci95") or (None, None)
        usable = value is not None and low is not None and high is not None and high > low
        if usable and log:
            usable = value > 0 and low > 0
        if not usable:
            excluded.append(row["name"])
            continue
        ms.append(row["m"])
        values.append(value)
        errors.append((math.log(high / low) if log else high - low) / (2 * Z95))
    return np.array(ms, float), np.array(values, float), np.array(errors, float), excluded


def _quality(fit, excluded) -> dict:
    return {**fit.summary_json(), "excluded": excluded}


def fit_beta(rows) -> dict:
    m, beta, errors, excluded = _points(rows, "beta", log=False)
    try:
        fit = jamming.fit_beta_of_m(m, beta, errors)
    except FitError as err:
        return {"error": str(err), "excluded": excluded}
    return {"model": "beta(m) = beta_inf + (beta_1 - beta_inf)/m",
            "beta_inf": fit["beta_inf"].to_json(), "beta_1": fit["beta_1"].to_json(), **_quality(fit, excluded)}


def fit_k(rows, key: str = "K") -> dict:
    """K (Pa) or K_over_kappa: K(m) = K_1^(1/m) K_inf^(1 - 1/m)."""
    m, k, errors, excluded = _points(rows, key, log=True)
    try:
        fit = jamming.fit_k_of_m(m, k, errors)
    except FitError as err:
        return {"error": str(err), "excluded": excluded}
    return {"model": f"{key}(m) = {key}_1^(1/m) {key}_inf^(1 - 1/m), fitted in ln {key}",
            f"{key}_1": fit["K_1"].to_json(), f"{key}_inf": fit["K_inf"].to_json(), **_quality(fit, excluded)}


def beta_curve(fit: dict, m):
    m = np.asarray(m, float)
    return fit["beta_inf"]["value"] + (fit["beta_1"]["value"] - fit["beta_inf"]["value"]) / m


def k_curve(fit: dict, m, key: str = "K"):
    inv = 1.0 / np.asarray(m, float)
    return np.exp(inv * math.log(fit[f"{key}_1"]["value"]) + (1 - inv) * math.log(fit[f"{key}_inf"]["value"]))
