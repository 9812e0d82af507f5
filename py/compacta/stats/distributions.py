"""Contact-force and contact-radius distributions (SPEC section 5), fitted by maximum likelihood.

All three forms are members of one family in x > 0 (x = f/f_av or a/a_av)::

    P(x) = x^(q(gamma-1)) exp[-(lambda |x^q - c|)^alpha] / Z,     (lambda^alpha |.|^alpha = (lambda |.|)^alpha)

- forces, particle-particle: q = 3/(2+1/m); free alpha, gamma; c = f_0 = (alpha - 1/q)^(1/2),
  lambda = alpha^(1/2) - 1/2                                         ((2 + 1/m)/3 = 1/q)
- forces, particle-wall: q = 3/(2+1/m); free alpha, lambda; c = f_0 = alpha - 1/q, gamma = 2 - 1/q
- contact radii: q = 3; free alpha, a_0 (= c), gamma, lambda.

Normalisation: with u = x^q, Z = (1/q) int_0^inf u^e `exp[-(lambda |u - c|)^alpha]` du, e = gamma + 1/q - 2.
The density is normalisable iff e > -1, i.e. gamma > 1 - 1/q (for q = 1 this is the gamma > 0 of the
SPEC; for q > 1 it is stricter). u^e is singular at 0 when e < 0: the piece next to 0 is integrated after
the substitution u = t^(1/(e+1)), which removes the singularity, by fixed Gauss-Legendre rules (checked
against scipy.integrate.quad in the tests).

Maximum likelihood runs in a transformed space where every constraint is automatically met
(alpha = 1 + exp(s), lambda = exp(t), gamma = 1 - 1/q + exp(r)); the 95 % intervals are Wald intervals
from the observed information (numerical Hessian of the negative log-likelihood) in that space, mapped
back through the monotone transforms (so they are asymmetric and respect the constraints).

Identifiability: a parameter is reported as not identifiable (interval (None, None), flag and reason)
when the observed information is not positive definite, or when its interval is wider than
NOT_IDENTIFIED_WIDTH = 10 times `|value|` (`max(|a_0|, 1)` for the location a_0): a flat direction of
the likelihood, for example a_0 -> -inf with lambda -> 0, where the radius form degenerates to
u^e exp(-k u). An estimate within 1e-4 of a constraint (alpha = 1, lambda = 0, gamma = 1 - 1/q) has
that end flagged at_bound.

Goodness of fit: the Kolmogorov-Smirnov statistic D = `sup |F_n - F|` of the sample against the fitted
CDF (quadrature of the fitted density, `cdf`) and its p-value from the Kolmogorov distribution
(scipy.stats.kstest). The parameters were fitted to the same sample, which makes this p-value too large
(Lilliefors): a fit flagged by it misfits for certain. The fit is flagged (describes_data False) when
p < KS_P_MIN = 0.01.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, stats

from .estimate import Estimate, exact
from .lsq import FitError

Z95 = 1.959963984540054
MIN_SAMPLES = 50
NOT_IDENTIFIED_WIDTH = 10.0        # an interval wider than this times |value| is not an estimate
AT_BOUND_TOLERANCE = 1e-4          # a value this close to a constraint has that interval end at the bound
KS_P_MIN = 0.01                    # fits with a KS p-value below this are flagged as not describing the data


def hardening_q(m: float) -> float:
    """q = 3/(2 + 1/m): f is proportional to a^(2+1/m), so f^q is proportional to a^3."""
    return 3.0 / (2.0 + 1.0 / m)


# Gauss-Legendre nodes on [0, 1], shared by every normalisation: a fixed rule makes log Z a smooth
# function of the parameters (adaptive quadrature's error jumps, which spoils the finite-difference
# Hessian), and evaluating it is one vectorised expression.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(24)
_GL_NODES = 0.5 * (_GL_NODES + 1.0)
_GL_WEIGHTS = 0.5 * _GL_WEIGHTS
_PEAK_OFFSETS = np.array([-40.0, -12.0, -4.0, -1.0, 0.0, 1.0, 4.0, 12.0, 40.0])   # in widths 1/lambda


def _panels(q, alpha, gamma, lam, c):
    """Exponent e, head end b0 and panel edges in u = x^q (see log_normaliser)."""
    e = gamma + 1.0 / q - 2.0
    top = max(c, 0.0) + 40.0 / lam
    # scale on which g changes near u = 0: |d/du (lambda|u - c|)^alpha| at 0 is alpha lambda (lambda|c|)^(alpha-1)
    slope = alpha * lam * max(lam * abs(c), 1e-3) ** (alpha - 1.0)
    b0 = 1e-3 * min(top, 1.0 / max(slope, 1e-300), c if c > 0 else np.inf)
    ratio = top / b0
    geometric = b0 * 4.0 ** np.arange(int(np.ceil(np.log(ratio) / np.log(4.0))) + 1) if ratio > 1 else np.array([b0])
    peak = c + _PEAK_OFFSETS / lam
    edges = np.unique(np.concatenate([geometric, peak[(peak > b0) & (peak < top)], [top]]))
    return e, b0, edges[edges <= top]


def _log_panel_terms(e, b0, edges, alpha, lam, c, nodes, weights):
    """log of the Gauss-Legendre terms: the head [0, b0] after u = t^(1/(e+1)), then each panel."""
    p = e + 1.0
    t_end = b0 ** p
    u0 = (nodes * t_end) ** (1.0 / p)
    head = np.log(weights * t_end / p) - (lam * np.abs(u0 - c)) ** alpha
    lengths = np.diff(edges)
    u = edges[:-1, None] + lengths[:, None] * nodes[None, :]
    wu = lengths[:, None] * weights[None, :]
    body = np.log(wu) + e * np.log(u) - (lam * np.abs(u - c)) ** alpha
    return head, body


def log_normaliser(q, alpha, gamma, lam, c) -> float:
    """log of int_0^inf `x^(q(gamma-1)) exp[-(lambda|x^q - c|)^alpha]` dx.

    In u = x^q the integrand is u^e g(u) / q with g = `exp[-(lambda|u - c|)^alpha]`, e = gamma + 1/q - 2 > -1.
    Panels: [0, b0] with b0 so small that g is constant on it to 1e-3, where the substitution
    u = t^(1/(e+1)) absorbs the u^e singularity; then geometric panels (ratio 4) that resolve u^e and
    the fall of g whatever its scale; and panels at c +- 1, 4, 12, 40 widths 1/lambda that resolve the
    peak and put its kink (`|u - c|^alpha`) on a panel end. exp(-40) ends the range.
    """
    e = gamma + 1.0 / q - 2.0
    if not (e > -1.0 and lam > 0 and alpha > 0):
        return np.inf
    e, b0, edges = _panels(q, alpha, gamma, lam, c)
    head, body = _log_panel_terms(e, b0, edges, alpha, lam, c, _GL_NODES, _GL_WEIGHTS)
    # in logs: far in the tails the terms underflow one by one, not all together
    terms = np.concatenate([head, body.ravel()])
    peak = terms.max()
    log_total = peak + np.log(np.sum(np.exp(terms - peak))) - np.log(q)
    return float(log_total) if np.isfinite(log_total) else np.inf


_SUB_PANELS = 16
_CDF_NODES, _CDF_WEIGHTS = np.polynomial.legendre.leggauss(8)
_CDF_NODES = 0.5 * (_CDF_NODES + 1.0)
_CDF_WEIGHTS = 0.5 * _CDF_WEIGHTS


def cdf(x, q, alpha, gamma, lam, c):
    """P(X <= x) of the normalised density, by the quadrature of log_normaliser on a refined grid.

    Each panel of log_normaliser is cut into 16 sub-panels integrated by 8-point Gauss-Legendre rules,
    which gives the CDF at their ends; from the sub-panel end below each sample the rest is one more
    8-point rule on [end, u]. On the head [0, b0], where g is constant to 1e-3, the CDF is
    F(b0) (u/b0)^(e+1), the exact shape of the integrable singularity. The tests check it against
    adaptive quadrature.
    """
    x = np.asarray(x, float)
    e, b0, edges = _panels(q, alpha, gamma, lam, c)
    fine = (edges[:-1, None] + np.diff(edges)[:, None] * np.arange(_SUB_PANELS)[None, :] / _SUB_PANELS).ravel()
    fine = np.append(fine, edges[-1])
    head, body = _log_panel_terms(e, b0, fine, alpha, lam, c, _CDF_NODES, _CDF_WEIGHTS)
    scale = max(head.max(), body.max())
    masses = np.concatenate([[np.sum(np.exp(head - scale))], np.sum(np.exp(body - scale), axis=1)])
    cumulative = np.cumsum(masses)
    total = cumulative[-1]
    u = np.where(x > 0, x, 0.0) ** q
    out = np.ones_like(u)
    inside = (u >= b0) & (u < fine[-1])
    k = np.searchsorted(fine, u[inside], side="right") - 1
    start = fine[k]
    length = u[inside] - start
    nodes = start[:, None] + length[:, None] * _CDF_NODES[None, :]
    partial = np.sum(length[:, None] * _CDF_WEIGHTS[None, :]
                     * np.exp(e * np.log(nodes) - (lam * np.abs(nodes - c)) ** alpha - scale), axis=1)
    out[inside] = (cumulative[k] + partial) / total
    head_part = u < b0
    out[head_part] = cumulative[0] / total * (u[head_part] / b0) ** (e + 1.0)
    return np.clip(out, 0.0, 1.0)
    return out


def log_pdf(x, q, alpha, gamma, lam, c):
    x = np.asarray(x, float)
    with np.errstate(divide="ignore"):
        return (q * (gamma - 1.0) * np.log(x) - (lam * np.abs(x ** q - c)) ** alpha
                - log_normaliser(q, alpha, gamma, lam, c))


# ---- the three constrained models ----

@dataclass(frozen=True)
class Model:
    """Which parameters are free, how they map to (alpha, gamma, lambda, c), and the transforms."""

    kind: str                      # "force_pp", "force_pw", "radius"
    q: float
    free: tuple                    # names of the free parameters, in order

    # transforms: internal (unbounded) <-> natural
    def gamma_floor(self) -> float:
        return max(0.0, 1.0 - 1.0 / self.q)

    def to_natural(self, t) -> dict:
        out = {}
        for name, v in zip(self.free, t):
            if name != "a_0":
                v = min(max(float(v), -60.0), 60.0)  # the optimizer may probe far out; exp must stay finite
            if name == "alpha":
                out[name] = 1.0 + np.exp(v)
            elif name in ("lambda",):
                out[name] = np.exp(v)
            elif name == "gamma":
                out[name] = self.gamma_floor() + np.exp(v)
            else:                  # a_0: any real
                out[name] = v
        return out

    def to_internal(self, natural: dict) -> np.ndarray:
        t = []
        for name in self.free:
            v = natural[name]
            if name == "alpha":
                t.append(np.log(max(v - 1.0, 1e-12)))
            elif name == "lambda":
                t.append(np.log(v))
            elif name == "gamma":
                t.append(np.log(max(v - self.gamma_floor(), 1e-12)))
            else:
                t.append(v)
        return np.array(t, float)

    def lower_bound(self, name):
        """The constraint a free parameter approaches at -inf of its transform (None for a_0)."""
        return {"alpha": 1.0, "lambda": 0.0, "gamma": self.gamma_floor()}.get(name)

    def natural_from_internal_value(self, name, v):
        return self.to_natural([v if n == name else 0.0 for n in self.free])[name]

    def shape(self, natural: dict) -> tuple:
        """(alpha, gamma, lambda, c) of the family from the free parameters."""
        a = natural["alpha"]
        inv_q = 1.0 / self.q
        if self.kind == "force_pp":
            return a, natural["gamma"], np.sqrt(a) - 0.5, np.sqrt(a - inv_q)
        if self.kind == "force_pw":
            return a, 2.0 - inv_q, natural["lambda"], a - inv_q
        return a, natural["gamma"], natural["lambda"], natural["a_0"]

    def derived(self, natural: dict) -> dict:
        """The constrained parameters (functions of the free ones), by name."""
        a, g, lam, c = self.shape(natural)
        if self.kind == "force_pp":
            return {"lambda": lam, "f_0": c}
        if self.kind == "force_pw":
            return {"gamma": g, "f_0": c}
        return {}

    def start(self, x) -> dict:
        if self.kind == "force_pp":
            return {"alpha": 1.5, "gamma": max(1.5, self.gamma_floor() + 0.5)}
        if self.kind == "force_pw":
            return {"alpha": 1.5, "lambda": 1.0}
        u = x ** self.q
        return {"alpha": 2.0, "a_0": float(np.median(u)), "gamma": 1.5, "lambda": 1.0 / max(np.std(u), 1e-3)}


def force_model(m: float, contact: str) -> Model:
    """contact: "pp" (particle-particle) or "pw" (particle-wall)."""
    q = hardening_q(m)
    if contact == "pp":
        return Model("force_pp", q, ("alpha", "gamma"))
    if contact == "pw":
        return Model("force_pw", q, ("alpha", "lambda"))
    raise ValueError(f"contact must be 'pp' or 'pw', got {contact!r}")


def radius_model() -> Model:
    return Model("radius", 3.0, ("alpha", "a_0", "gamma", "lambda"))


@dataclass
class DistributionFit:
    model: Model
    parameters: dict               # name -> Estimate, free parameters
    derived: dict                  # name -> Estimate, constrained ones
    n: int
    mean: float                    # f_av or a_av the samples were divided by
    nll: float
    converged: bool
    natural: dict = field(repr=False, default_factory=dict)
    ks_statistic: float = float("nan")
    ks_p_value: float = float("nan")

    @property
    def describes_data(self) -> bool:
        """False when the KS test rejects the fitted density at the 1 % level (KS_P_MIN)."""
        return bool(self.ks_p_value >= KS_P_MIN)

    @property
    def identifiable(self) -> bool:
        return all(e.identifiable for e in self.parameters.values())

    def pdf(self, x):
        return np.exp(log_pdf(x, self.model.q, *self.model.shape(self.natural)))

    def cdf(self, x):
        return cdf(x, self.model.q, *self.model.shape(self.natural))

    def to_json(self) -> dict:
        out = {name: est.to_json() for name, est in self.parameters.items()}
        out["derived"] = {name: est.to_json() for name, est in self.derived.items()}
        out.update(n=self.n, mean=self.mean, q=self.model.q, nll=self.nll, converged=self.converged,
                   ci_method="Wald from observed information in transformed parameters",
                   identifiable=self.identifiable,
                   goodness_of_fit={"ks_statistic": self.ks_statistic, "ks_p_value": self.ks_p_value,
                                    "describes_data": self.describes_data,
                                    "rule": f"KS p-value >= {KS_P_MIN} against the fitted CDF"})
        return out


def fit_distribution(model: Model, values, normalise: bool = True) -> DistributionFit:
    """Maximum-likelihood fit of the model to positive samples.

    normalise: divide the samples by their mean first (raw forces or radii -> f/f_av, a/a_av). The
    constrained forms do not force the fitted density to have mean 1, so a test that draws samples
    from P(x) with known parameters passes normalise=False."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values) & (values > 0)]
    if values.size < MIN_SAMPLES:
        raise FitError(f"{model.kind} fit needs at least {MIN_SAMPLES} non-zero contacts, got {values.size}")
    mean = float(values.mean()) if normalise else 1.0
    x = values / mean
    n = x.size
    sum_log_x = float(np.sum(np.log(x)))
    u = x ** model.q                              # precomputed: the only per-sample work left is |u - c|^alpha

    def nll(t):
        natural = model.to_natural(t)
        alpha, gamma, lam, c = model.shape(natural)
        if not (np.isfinite(alpha) and lam > 0):
            return np.inf
        log_z = log_normaliser(model.q, alpha, gamma, lam, c)
        if not np.isfinite(log_z):
            return np.inf
        value = -(model.q * (gamma - 1.0) * sum_log_x - np.sum((lam * np.abs(u - c)) ** alpha) - n * log_z)
        return value if np.isfinite(value) else np.inf

    t0 = model.to_internal(model.start(x))
    # Nelder-Mead is robust far from the optimum (the likelihood is flat in some directions there);
    # a quasi-Newton polish then converges tightly in a few gradient steps.
    res = optimize.minimize(nll, t0, method="Nelder-Mead",
                            options=dict(xatol=1e-5, fatol=1e-7 * n, maxiter=4000, maxfev=4000))
    polish = optimize.minimize(nll, res.x, method="BFGS", options=dict(gtol=1e-6 * n, maxiter=200))
    best = polish if polish.fun <= res.fun else res
    t_hat = best.x
    converged = bool(res.success or polish.success)

    hessian = _numerical_hessian(nll, t_hat)
    try:
        covariance = np.linalg.inv(hessian)
        ok = np.all(np.isfinite(covariance)) and np.all(np.diag(covariance) > 0)
    except np.linalg.LinAlgError:
        ok = False
    natural = model.to_natural(t_hat)
    parameters = {}
    for k, name in enumerate(model.free):
        value = natural[name]
        floor = model.lower_bound(name)
        at_low = floor is not None and value - floor <= AT_BOUND_TOLERANCE * max(1.0, abs(floor))
        if ok:
            half = Z95 * np.sqrt(covariance[k, k])
            low = model.natural_from_internal_value(name, t_hat[k] - half)
            high = model.natural_from_internal_value(name, t_hat[k] + half)
            est = Estimate(value, (floor if at_low else low, high), (bool(at_low), False))
            # a_0 is a location in u = (a/a_av)^3, which is of order 1: its width is judged against max(|a_0|, 1)
            scale = max(abs(value), 1.0) if name == "a_0" else abs(value)
            scale_text = "max(|value|, 1)" if name == "a_0" else "|value|"
            if not (np.isfinite(low) and np.isfinite(high)) or high - low > NOT_IDENTIFIED_WIDTH * scale:
                est = est.not_identified(f"95 % interval [{low:.3g}, {high:.3g}] wider than "
                                         f"{NOT_IDENTIFIED_WIDTH:g} x {scale_text}")
        else:
            est = Estimate(value, (None, None), (bool(at_low), False)).not_identified(
                "observed information not positive definite")
        parameters[name] = est
    derived = _derived_estimates(model, natural, parameters)
    fit = DistributionFit(model, parameters, derived, n, mean, float(best.fun), converged, natural)
    ks = stats.kstest(x, fit.cdf)
    fit.ks_statistic, fit.ks_p_value = float(ks.statistic), float(ks.pvalue)
    return fit


def _derived_estimates(model, natural, parameters) -> dict:
    values = model.derived(natural)
    if model.kind == "force_pp":
        alpha = parameters["alpha"]
        inv_q = 1.0 / model.q
        return {"lambda": alpha.mapped(lambda a: np.sqrt(a) - 0.5),
                "f_0": alpha.mapped(lambda a: np.sqrt(a - inv_q))}
    if model.kind == "force_pw":
        inv_q = 1.0 / model.q
        return {"gamma": exact(values["gamma"]), "f_0": parameters["alpha"].mapped(lambda a: a - inv_q)}
    return {}


def _numerical_hessian(f, x, step=1e-3):
    """Central-difference Hessian; the step is large enough that quadrature noise (relative 1e-11 of
    log Z, times n) stays far below the curvature it measures."""
    x = np.asarray(x, float)
    k = x.size
    h = step * np.maximum(1.0, np.abs(x))
    f0 = f(x)
    hess = np.empty((k, k))
    for i in range(k):
        ei = np.zeros(k)
        ei[i] = h[i]
        hess[i, i] = (f(x + ei) - 2 * f0 + f(x - ei)) / h[i] ** 2
        for j in range(i + 1, k):
            ej = np.zeros(k)
            ej[j] = h[j]
            hess[i, j] = hess[j, i] = (f(x + ei + ej) - f(x + ei - ej) - f(x - ei + ej) + f(x - ei - ej)) \
                / (4 * h[i] * h[j])
    return hess


def fit_forces(forces, m: float, contact: str, normalise: bool = True) -> DistributionFit:
    return fit_distribution(force_model(m, contact), forces, normalise)


def fit_radii(radii, normalise: bool = True) -> DistributionFit:
    return fit_distribution(radius_model(), radii, normalise)
