"""The two-parameter limit of the contact-radius form, for the states whose four parameters are not
identifiable (distributions.py, doc/statistics.md "What a number can be trusted for").

The radius form is `P(x) ~ x^(3(gamma-1)) exp[-(lambda |x^3 - a_0|)^alpha]` with x = a/a_av. Its likelihood is
flat along a_0 -> -inf with lambda -> 0: there `(lambda (u - a_0))^alpha = (lambda |a_0|)^alpha (1 + u/|a_0|)^alpha
~ const + k u` for `u = x^3 << |a_0|`, with `k = alpha lambda^alpha |a_0|^(alpha-1)`, so the form tends to

    P_u(u) ~ u^e exp(-k u),    e = gamma + 1/3 - 2,

a gamma distribution in u = x^3 with shape e + 1 and rate k. Its two parameters are what one state of a bed
determines when the four are not: gamma and k are fitted here by maximum likelihood (scipy.stats.gamma with
location 0), with Wald intervals from the gamma distribution's Fisher information per sample
[[psi'(s), 1/k], [1/k, s/k^2]] (s = e + 1), and a KS test against the fitted CDF (the same rule as the form's).
"""
from __future__ import annotations

import numpy as np
from scipy import special, stats

from .distributions import KS_P_MIN, MIN_SAMPLES, Z95
from .estimate import Estimate
from .lsq import FitError

Q = 3.0


def fit_radius_limit(radii, normalise: bool = True) -> dict:
    """{"gamma", "k": estimate (JSON), n, goodness_of_fit, form} of the limit u^e exp(-k u), u = (a/a_av)^3."""
    a = np.asarray(radii, float)
    a = a[np.isfinite(a) & (a > 0)]
    if a.size < MIN_SAMPLES:
        raise FitError(f"radius limit fit needs at least {MIN_SAMPLES} contacts, got {a.size}")
    x = a / a.mean() if normalise else a
    u = x ** Q
    shape, _, scale = stats.gamma.fit(u, floc=0.0)
    rate = 1.0 / scale
    n = u.size
    information = n * np.array([[special.polygamma(1, shape), 1.0 / rate], [1.0 / rate, shape / rate ** 2]])
    covariance = np.linalg.inv(information)
    half_shape, half_rate = Z95 * np.sqrt(np.diag(covariance))
    offset = 2.0 - 1.0 / Q - 1.0          # gamma = e + 2 - 1/q, e = shape - 1
    gamma = Estimate(shape + offset, (shape - half_shape + offset, shape + half_shape + offset))
    k = Estimate(rate, (rate - half_rate, rate + half_rate))
    ks = stats.kstest(u, stats.gamma(shape, scale=scale).cdf)
    return {"form": "P(u) ~ u^(gamma + 1/3 - 2) exp(-k u), u = (a/a_av)^3: the radius form's limit "
                    "a_0 -> -inf, lambda -> 0", "gamma": gamma.to_json(), "k": k.to_json(), "n": int(n),
            "ci_method": "Wald from the gamma distribution's Fisher information",
            "goodness_of_fit": {"ks_statistic": float(ks.statistic), "ks_p_value": float(ks.pvalue),
                                "describes_data": bool(ks.pvalue >= KS_P_MIN),
                                "rule": f"KS p-value >= {KS_P_MIN} against the fitted CDF"}}
