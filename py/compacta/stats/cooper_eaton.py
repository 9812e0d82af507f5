"""Cooper and Eaton's compaction equation, fitted to a compaction curve (doc/statistics.md, "Compaction
equations"). It describes densification as two processes that fill voids of two sizes, each setting in at
its own pressure scale:

    F = (V_0 - V)/(V_0 - V_s) = a_1 exp(-k_1/P) + a_2 exp(-k_2/P),     k_1 < k_2,

with V_s the volume of the solid itself. At fixed mass V is proportional to 1/D, so F = (1 - D_0/D)/(1 - D_0)
(Kawakita's strain over its largest value). a_1 + a_2 is the share of the voids the two processes fill; it is
1 when they fill all of them.

Unlike Heckel's and Kawakita's, the equation has no linear form: it is nonlinear least squares of F against P
(scipy.optimize.least_squares), unweighted like the other two, in the parameters (a_1, a_2, ln k_1, ln k_2)
with the pressures scaled by their largest value, and a_i >= 0. The sum of two exponentials of 1/P has
minima in which one term stands in for the other, so the fit starts from a grid of pressure-scale pairs and
keeps the best. Intervals are Student-t 95 % at n - 4 degrees of freedom from the covariance s^2 (J^T J)^-1 at
the minimum (so a k's interval maps from ln k's end to end; a share's lower end stops at 0, marked as at the
bound); a fit whose two terms the data cannot tell apart (J^T J singular, or a_i at its bound of zero) is an
error that says so, not a number.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, stats as scipy_stats

from .compaction_equations import EquationFitError, equation_json, kawakita_strain, pressure_window
from .estimate import Estimate, finite_or_none

MIN_POINTS = 6                       # four parameters and at least two degrees of freedom
START_LN_SCALES = np.linspace(-7.0, 1.0, 9)   # ln(k / P_max) of the starting grid: 1e-3 P_max to 3 P_max
# J^T J with a reciprocal condition number below this is singular to the fit: the two terms are one.
RCOND_SINGULAR = 1e-12
FORM = "(1 - D_0/D)/(1 - D_0) = a_1 exp(-k_1/P) + a_2 exp(-k_2/P), k_1 < k_2"


def fractional_compaction(density, initial_density: float):
    """F = (V_0 - V)/(V_0 - V_s) = (1 - D_0/D)/(1 - D_0): the share of the initial voids that is gone."""
    d0 = float(initial_density)
    return kawakita_strain(density, d0) / (1.0 - d0)


def model(pressure, a1, k1, a2, k2):
    """Cooper and Eaton's F at pressures P > 0."""
    p = np.asarray(pressure, float)
    return a1 * np.exp(-k1 / p) + a2 * np.exp(-k2 / p)


@dataclass
class CooperEatonFit:
    parameters: dict                 # a_1, k_1, a_2, k_2, a_sum -> Estimate
    points: int
    r_squared: float
    largest_residual: float          # in units of F
    pressure_range: tuple
    density_range: tuple
    requested_range: tuple
    notes: list = field(default_factory=list)

    def __getitem__(self, name) -> Estimate:
        return self.parameters[name]

    def to_json(self) -> dict:
        fit = {"method": "nonlinear least squares of F against P, best of a grid of starts",
               "points": self.points, "r_squared": finite_or_none(self.r_squared),
               "largest_residual": finite_or_none(self.largest_residual)}
        return equation_json(self.parameters, FORM, fit, self.pressure_range, self.density_range,
                             self.requested_range, self.notes)


def cooper_eaton(rho, pressure, initial_density: float, pressure_range=None) -> CooperEatonFit:
    """The fit over the loaded states with P in pressure_range ((low, high) in Pa, either end None: open)."""
    d0 = float(initial_density)
    if not 0.0 < d0 < 1.0:
        raise ValueError(f"initial density must lie in (0, 1), got {d0!r}")
    d, p, requested = pressure_window(rho, pressure, pressure_range)
    if d.size < MIN_POINTS:
        raise EquationFitError(f"{d.size} states, Cooper-Eaton's four parameters with intervals need at least "
                               f"{MIN_POINTS}")
    if np.ptp(p) <= 0.0:
        raise EquationFitError("every state has the same pressure")
    f = fractional_compaction(d, d0)
    if np.any(f <= 0.0):
        raise EquationFitError(f"a loaded state is not denser than the initial density {d0:.4f}: F <= 0")
    scale = float(p.max())
    u = p / scale
    best = _best_minimum(u, f)
    if best is None:
        raise EquationFitError("no start of the grid reached a minimum")
    x, residuals, jacobian = best.x, best.fun, best.jac
    if np.any(best.active_mask[:2] != 0):
        raise EquationFitError("one term of the best fit has a share a_i = 0: the curve needs only one process "
                               "here, and the two-term form does not determine its parameters")
    if np.any(best.active_mask[2:] != 0):
        raise EquationFitError("a pressure scale of the best fit ran to the end of its range (e^-40 to e^40 "
                               "times the largest pressure): the curve does not bound it")
    dof = d.size - 4
    s2 = float(residuals @ residuals) / dof
    information = jacobian.T @ jacobian
    if 1.0 / np.linalg.cond(information) < RCOND_SINGULAR:
        raise EquationFitError("the two terms cannot be told apart on this curve (singular J^T J): "
                               "their pressure scales or shares trade off against each other")
    try:
        covariance = s2 * np.linalg.inv(information)
    except np.linalg.LinAlgError:
        raise EquationFitError("the two terms cannot be told apart on this curve (J^T J not invertible)") from None
    t95 = float(scipy_stats.t.ppf(0.975, dof))
    se = np.sqrt(np.maximum(np.diag(covariance), 0.0))
    order = (0, 1) if x[2] <= x[3] else (1, 0)        # term 1 is the one of the lower pressure scale
    parameters = {}
    for label, term in zip(("1", "2"), order):
        parameters[f"a_{label}"] = _share(float(x[term]), t95 * float(se[term]))
        half = t95 * float(se[2 + term])
        parameters[f"k_{label}"] = Estimate(scale * math.exp(x[2 + term]),
                                            (_scaled_exp(scale, x[2 + term] - half),
                                             _scaled_exp(scale, x[2 + term] + half)))
    sum_se = math.sqrt(max(covariance[0, 0] + covariance[1, 1] + 2.0 * covariance[0, 1], 0.0))
    parameters["a_sum"] = _share(float(x[0] + x[1]), t95 * sum_se)
    total = float(np.sum((f - f.mean()) ** 2))
    r_squared = 1.0 - float(residuals @ residuals) / total if total > 0.0 else float("nan")
    notes = []
    if parameters["k_1"].ci95[1] is not None and parameters["k_2"].ci95[0] is not None \
            and parameters["k_1"].ci95[1] >= parameters["k_2"].ci95[0]:
        notes.append("the intervals of k_1 and k_2 overlap: the two pressure scales are not resolved apart")
    return CooperEatonFit(parameters, int(d.size), r_squared, float(np.max(np.abs(residuals))),
                          (float(p.min()), float(p.max())), (float(d.min()), float(d.max())), requested, notes)


def _share(value: float, half: float) -> Estimate:
    """A share a >= 0 with its symmetric interval, the lower end held at the constraint a >= 0 (marked)."""
    low = value - half
    return Estimate(value, (max(low, 0.0), value + half), at_bound=(low < 0.0, False))


def _scaled_exp(scale: float, ln_value: float):
    """scale e^ln_value for an interval end; None (unbounded) past what a double holds."""
    if ln_value > 700.0:
        return None
    return scale * math.exp(ln_value)


def _best_minimum(u, f):
    """The lowest minimum of the least squares over the starting grid (k_1 < k_2, shares half of F's top)."""
    def residual(x):
        return model(u, x[0], math.exp(x[2]), x[1], math.exp(x[3])) - f

    def jacobian(x):
        e1, e2 = np.exp(-math.exp(x[2]) / u), np.exp(-math.exp(x[3]) / u)
        return np.column_stack([e1, e2, -x[0] * e1 * math.exp(x[2]) / u, -x[1] * e2 * math.exp(x[3]) / u])

    share = 0.5 * float(f.max())
    best = None
    for low, high in itertools.combinations(START_LN_SCALES, 2):
        start = np.array([share, share, low, high])
        with np.errstate(over="ignore", under="ignore"):
            result = optimize.least_squares(residual, start, jac=jacobian, method="trf", x_scale="jac",
                                            bounds=([0.0, 0.0, -40.0, -40.0], [np.inf, np.inf, 40.0, 40.0]))
        if np.all(np.isfinite(result.fun)) and (best is None or result.cost < best.cost):
            best = result
    return best


def fit_json(rho, pressure, initial_density: float, pressure_range=None) -> dict:
    """The fit as the analysis writes it: its JSON, or {"error": why}."""
    try:
        return cooper_eaton(rho, pressure, initial_density, pressure_range).to_json()
    except EquationFitError as err:
        return {"error": str(err)}
