"""Nonlinear least squares with profile-likelihood confidence intervals.

Model: y_k = model(p) + e_k with e_k independent Gaussian of unknown common variance s^2. The fit
minimises RSS(p); s^2 is estimated as RSS_min / (n - p). The profile of parameter i is

    RSS_i(v) = min over the other parameters of RSS(p | p_i = v),

and the 95 % interval is the set of v with  (RSS_i(v) - RSS_min) / s^2 <= F_0.95(1, n - p).
(RSS_i - RSS_min)/s^2 is 2 * Delta NLL of the Gaussian likelihood at the estimated variance; the F quantile
rather than chi2_0.95(1) = 3.84 is the small-sample form of the same test (it tends to 3.84 for many
points) and makes the interval exact, t-based, for a parameter that enters linearly. Unlike the
covariance diagonal, the profile follows the curved valley of strongly correlated parameters such as
rho_c and the exponent, and gives asymmetric intervals when the data call for them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, stats

from .estimate import Estimate


class FitError(RuntimeError):
    """A fit that cannot be made (too few points, no convergence)."""


@dataclass
class LeastSquaresFit:
    names: list
    values: np.ndarray
    estimates: dict               # name -> Estimate
    rss: float
    n_points: int
    residual_variance: float
    covariance: np.ndarray = field(repr=False)
    ci_method: str = "profile likelihood"

    @property
    def dof(self) -> int:
        return self.n_points - len(self.names)

    def __getitem__(self, name) -> Estimate:
        return self.estimates[name]

    def summary_json(self) -> dict:
        return {"n_points": self.n_points, "dof": self.dof, "rss": float(self.rss),
                "residual_std": float(np.sqrt(self.residual_variance)), "ci_method": self.ci_method}


def _solve(residuals, p0, lower, upper):
    p0 = np.clip(np.asarray(p0, float), lower, upper)
    # least_squares wants strictly interior starts
    span = np.where(np.isfinite(upper - lower), upper - lower, 1.0)
    p0 = np.clip(p0, lower + 1e-10 * span, upper - 1e-10 * span)
    res = optimize.least_squares(residuals, p0, bounds=(lower, upper), method="trf",
                                 xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    return res


def fit_least_squares(residuals, starts, names, lower, upper, profile=True) -> LeastSquaresFit:
    """Minimise sum(residuals(p)^2) from each start (the best wins); intervals by profile likelihood.

    residuals(p) returns the vector of residuals (data - model, possibly in a transformed space);
    lower/upper are the parameter bounds (use -inf/inf for none).
    """
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    best = None
    for p0 in starts:
        res = _solve(residuals, p0, lower, upper)
        if np.all(np.isfinite(res.fun)) and (best is None or res.cost < best.cost):
            best = res
    if best is None:
        raise FitError("least squares did not converge from any start")
    values = best.x
    rss = 2.0 * best.cost
    n = best.fun.size
    k = len(names)
    dof = n - k
    s2 = rss / dof if dof > 0 else np.nan
    jac = best.jac
    try:
        covariance = np.linalg.pinv(jac.T @ jac) * s2
    except np.linalg.LinAlgError:
        covariance = np.full((k, k), np.nan)
    estimates = {}
    for i, name in enumerate(names):
        if not profile or not np.isfinite(s2) or s2 <= 0:
            estimates[name] = _wald(values[i], covariance[i, i], dof, lower[i], upper[i])
            continue
        estimates[name] = _profile_interval(residuals, values, i, rss, s2, dof, lower, upper,
                                            np.sqrt(abs(covariance[i, i])))
    return LeastSquaresFit(list(names), values, estimates, rss, n, s2, covariance,
                           "profile likelihood" if profile else "covariance (Wald)")


def _wald(value, variance, dof, low_bound, high_bound) -> Estimate:
    if dof <= 0 or not np.isfinite(variance):
        return Estimate(value, (None, None))
    half = stats.t.ppf(0.975, dof) * np.sqrt(variance)
    low, high = value - half, value + half
    return Estimate(value, (max(low, low_bound), min(high, high_bound)),
                    (low < low_bound, high > high_bound))


def _profile_interval(residuals, values, i, rss_min, s2, dof, lower, upper, standard_error) -> Estimate:
    critical = stats.f.ppf(0.95, 1, dof)
    free = np.arange(values.size) != i
    warm = {}                                           # v -> optimum of the other parameters

    def excess(v):
        """(RSS_i(v) - RSS_min)/s^2 - critical: negative inside the interval."""
        if values.size == 1:
            rss = float(np.sum(residuals(np.array([v])) ** 2))
        else:
            nearest = min(warm, key=lambda w: abs(w - v)) if warm else values[i]
            start = warm.get(nearest, values[free])

            def sub(q):
                p = values.copy()
                p[free] = q
                p[i] = v
                return residuals(p)
            res = _solve(sub, start, lower[free], upper[free])
            warm[v] = res.x
            rss = 2.0 * res.cost
        return max(rss - rss_min, 0.0) / s2 - critical

    ends, hit = [], []
    for direction, bound in ((-1.0, lower[i]), (1.0, upper[i])):
        step = standard_error if np.isfinite(standard_error) and standard_error > 0 else 0.0
        step = max(step, 1e-6 * max(abs(values[i]), 1e-3))
        inside = values[i]
        end, at_bound = None, False
        for _ in range(60):
            trial = values[i] + direction * step
            if direction * (trial - bound) >= 0:         # the next trial would leave the domain
                trial = bound
                if not np.isfinite(bound):
                    break
            if excess(trial) > 0:
                try:
                    end = optimize.brentq(excess, min(inside, trial), max(inside, trial),
                                          xtol=1e-10 * (1 + abs(trial)))
                except ValueError:
                    # The re-optimised profile is not monotone between the two points (a second local
                    # minimum of the nuisance fit): keep the outer point, a conservative interval end.
                    end = trial
                break
            if trial == bound:
                end, at_bound = (bound if np.isfinite(bound) else None), True
                break
            inside = trial
            step *= 2.0
        ends.append(end)
        hit.append(at_bound)
    return Estimate(values[i], tuple(ends), tuple(hit))
