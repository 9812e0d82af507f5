"""The compaction equations of powder technology, fitted to a compaction curve (doc/statistics.md, section
"Compaction equations"). D is the relative density (the recording's rho), P the punch pressure, D_0 the bed's
density before the first step.

- Heckel: ln(1/(1 - D)) = k P + A. The yield pressure is P_y = 1/k; D_A = 1 - exp(-A) is the density the
  linear part extrapolates to at P = 0, and D_B = D_A - D_0 the share of densification that the line does not
  describe (rearrangement, in Heckel's reading).
- Kawakita: the engineering volume strain C = (V_0 - V)/V_0 = a b P/(1 + b P). At constant mass V_0/V = D/D_0,
  so C = 1 - D_0/D. Fitted in its linear form P/C = P/a + 1/(a b): a is the limiting strain (at P -> inf) and
  P_K = 1/b the pressure at which C reaches a/2.

Both are ordinary least squares of the linear form against P, the way these plots are read in practice
(scipy.stats.linregress), over the loaded states in the pressure window asked for. Intervals are Student-t 95 %
intervals of slope and intercept; a parameter that is a monotone function of one of them maps its interval end
to end (P_y, D_A, a), and P_K = intercept/slope, which takes both, has the delta method's interval with their
covariance. The goodness of fit is R^2 of the linear form with the largest residual in it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats as scipy_stats

from .estimate import Estimate, exact, finite_or_none

MIN_POINTS = 3   # a line and an interval: n - 2 >= 1 degrees of freedom


class EquationFitError(ValueError):
    """The curve does not allow the fit (too few loaded states in the window, or a degenerate line)."""


@dataclass
class LinearFit:
    """A line y = slope x + intercept by ordinary least squares, with its 95 % intervals."""
    slope: float
    intercept: float
    slope_se: float
    intercept_se: float
    relative_covariance: float  # cov(slope, intercept) / (slope intercept), free of their scales (nan at 0)
    t95: float                  # Student t quantile at n - 2 degrees of freedom
    r_squared: float
    largest_residual: float     # in the units of y
    n: int

    def slope_estimate(self) -> Estimate:
        return _interval(self.slope, self.slope_se, self.t95)

    def intercept_estimate(self) -> Estimate:
        return _interval(self.intercept, self.intercept_se, self.t95)


@dataclass
class CompactionEquationFit:
    """One equation's fit: its parameters (name -> Estimate), the line behind them and the window it used."""
    form: str
    parameters: dict
    line: LinearFit
    pressure_range: tuple       # of the states fitted [Pa]
    density_range: tuple
    requested_range: tuple      # the window asked for (None: open)
    notes: list = field(default_factory=list)

    def __getitem__(self, name) -> Estimate:
        return self.parameters[name]

    def to_json(self) -> dict:
        fit = {"method": "ordinary least squares of the linear form against P",
               "points": self.line.n, "r_squared": finite_or_none(self.line.r_squared),
               "largest_residual": finite_or_none(self.line.largest_residual),
               "slope": self.line.slope_estimate().to_json(),
               "intercept": self.line.intercept_estimate().to_json()}
        return equation_json(self.parameters, self.form, fit, self.pressure_range, self.density_range,
                             self.requested_range, self.notes)


def equation_json(parameters: dict, form: str, fit: dict, pressure_range, density_range, requested_range,
                  notes) -> dict:
    """A compaction equation's JSON (doc/statistics.md): its parameters, its form, the fit's description with
    the window it used, and its warnings."""
    out = {name: estimate.to_json() for name, estimate in parameters.items()}
    out["form"] = form
    out["fit"] = {**fit, "pressure_range": [finite_or_none(v) for v in pressure_range],
                  "density_range": [finite_or_none(v) for v in density_range],
                  "requested_pressure_range": [finite_or_none(v) for v in requested_range]}
    if notes:
        out["warnings"] = list(notes)
    return out


def _interval(value, se, t95) -> Estimate:
    half = t95 * se
    return Estimate(value, (value - half, value + half)) if math.isfinite(half) else Estimate(value, (None, None))


def _reciprocal(estimate: Estimate, notes: list, name: str) -> Estimate:
    """1/x of a positive estimate: its interval maps end to end, reversed, while it stays above zero; an interval
    that reaches zero leaves 1/x unbounded above (noted)."""
    low, high = estimate.ci95
    if low is not None and low > 0.0 and high is not None:
        return Estimate(1.0 / estimate.value, (1.0 / high, 1.0 / low))
    notes.append(f"{name}: the interval of its reciprocal reaches zero, so {name} is not bounded above")
    return Estimate(1.0 / estimate.value, (1.0 / high if high else None, None))


def fit_line(x, y) -> LinearFit:
    """Ordinary least squares of y on x, with what the equations' intervals need. The regression runs on x and y
    divided by their largest magnitudes: a law of tiny stiffness has pressures whose squares underflow (κ = 1e-200
    Pa gives P ~ 1e-200 Pa), and the line's parameters scale back exactly."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.size < MIN_POINTS:
        raise EquationFitError(f"{x.size} points, a line with an interval needs at least {MIN_POINTS}")
    if np.ptp(x) <= 0.0:
        raise EquationFitError("every point has the same pressure")
    x_scale = float(np.max(np.abs(x)))
    y_scale = float(np.max(np.abs(y))) or 1.0
    u, v = x / x_scale, y / y_scale
    result = scipy_stats.linregress(u, v)
    residuals = v - (result.slope * u + result.intercept)
    total = float(np.sum((v - v.mean()) ** 2))
    r_squared = 1.0 - float(np.sum(residuals ** 2)) / total if total > 0.0 else float("nan")
    # cov(slope, intercept) of OLS is -mean(x) var(slope); relative to their product it is scale-free
    product = float(result.slope) * float(result.intercept)
    relative_covariance = -float(u.mean()) * float(result.stderr) ** 2 / product if product != 0.0 else float("nan")
    ratio = y_scale / x_scale
    return LinearFit(slope=float(result.slope) * ratio, intercept=float(result.intercept) * y_scale,
                     slope_se=float(result.stderr) * ratio, intercept_se=float(result.intercept_stderr) * y_scale,
                     relative_covariance=relative_covariance,
                     t95=float(scipy_stats.t.ppf(0.975, x.size - 2)), r_squared=r_squared,
                     largest_residual=float(np.max(np.abs(residuals))) * y_scale, n=int(x.size))


def heckel_ordinate(density):
    """ln(1/(1 - D)), the Heckel plot's ordinate."""
    return -np.log1p(-np.asarray(density, float))


def kawakita_strain(density, initial_density: float):
    """C = 1 - D_0/D, the volume strain of a die of fixed mass (Kawakita's P/C is pressure over it)."""
    return 1.0 - float(initial_density) / np.asarray(density, float)


def fittable(rho, pressure):
    """Whether each state can enter either fit: finite, and P > 0 (both forms need a loaded die)."""
    rho, pressure = np.asarray(rho, float), np.asarray(pressure, float)
    return np.isfinite(rho) & np.isfinite(pressure) & (pressure > 0.0)


def pressure_window(rho, pressure, pressure_range):
    """The fittable states inside the pressure window."""
    rho, pressure = np.asarray(rho, float), np.asarray(pressure, float)
    if rho.shape != pressure.shape:
        raise ValueError(f"rho and pressure differ in length ({rho.size} and {pressure.size})")
    low, high = pressure_range if pressure_range is not None else (None, None)
    if low is not None and high is not None and not low < high:
        raise ValueError(f"pressure range: the lower end {low:g} Pa must lie below the upper {high:g} Pa")
    keep = fittable(rho, pressure)
    if low is not None:
        keep &= pressure >= low
    if high is not None:
        keep &= pressure <= high
    return rho[keep], pressure[keep], (low, high)


def heckel(rho, pressure, pressure_range=None, initial_density: float | None = None) -> CompactionEquationFit:
    """Heckel's line ln(1/(1 - D)) = k P + A over the states with P in pressure_range ((low, high) in Pa, either
    end None for open)."""
    d, p, requested = pressure_window(rho, pressure, pressure_range)
    if np.any(d >= 1.0):
        raise EquationFitError("a state at relative density 1 or above has no Heckel ordinate ln(1/(1 - D))")
    line = fit_line(p, heckel_ordinate(d))
    k = line.slope_estimate()
    if not line.slope > 0.0:
        raise EquationFitError(f"the Heckel slope is {line.slope:.3g} 1/Pa: density does not rise with pressure")
    parameters = {"k": k, "A": line.intercept_estimate()}
    notes = []
    parameters["P_y"] = _reciprocal(k, notes, "P_y")
    parameters["D_A"] = parameters["A"].mapped(lambda a: 1.0 - math.exp(-a))
    if initial_density is not None:
        d0 = float(initial_density)
        parameters["D_0"] = exact(d0)
        parameters["D_B"] = parameters["D_A"].mapped(lambda v: v - d0)
    return CompactionEquationFit("ln(1/(1 - D)) = k P + A;  P_y = 1/k, D_A = 1 - exp(-A), D_B = D_A - D_0",
                                 parameters, line, (float(p.min()), float(p.max())), (float(d.min()), float(d.max())),
                                 requested, notes)


def kawakita(rho, pressure, initial_density: float, pressure_range=None) -> CompactionEquationFit:
    """Kawakita's line P/C = P/a + 1/(a b), C = 1 - D_0/D, over the states with P in pressure_range."""
    d0 = float(initial_density)
    if not 0.0 < d0 < 1.0:
        raise ValueError(f"initial density must lie in (0, 1), got {d0!r}")
    d, p, requested = pressure_window(rho, pressure, pressure_range)
    strain = kawakita_strain(d, d0)
    if np.any(strain <= 0.0):
        raise EquationFitError(f"a loaded state is not denser than the initial density {d0:.4f}: C <= 0")
    line = fit_line(p, p / strain)
    if not (line.slope > 0.0 and line.intercept > 0.0):
        raise EquationFitError(f"the Kawakita line P/C = {line.slope:.3g} P + {line.intercept:.3g} needs a positive "
                               "slope and intercept")
    notes = []
    a = _reciprocal(line.slope_estimate(), notes, "a")
    # P_K = 1/b = intercept / slope; delta method with the covariance of the two
    p_k = line.intercept / line.slope
    relative_variance = ((line.intercept_se / line.intercept) ** 2 + (line.slope_se / line.slope) ** 2
                         - 2.0 * line.relative_covariance)
    half = line.t95 * p_k * math.sqrt(max(relative_variance, 0.0))
    p_k_estimate = Estimate(p_k, (p_k - half, p_k + half))
    parameters = {"a": a, "P_K": p_k_estimate, "b": _reciprocal(p_k_estimate, notes, "b")}
    return CompactionEquationFit("P/C = P/a + 1/(a b), C = 1 - D_0/D;  P_K = 1/b", parameters, line,
                                 (float(p.min()), float(p.max())), (float(d.min()), float(d.max())), requested,
                                 notes)


def fit_equations(rho, pressure, initial_density: float, pressure_range=None) -> dict:
    """Both equations as the analysis writes them: name -> fit JSON, or {"error": why}."""
    out = {}
    for name, make in (("heckel", lambda: heckel(rho, pressure, pressure_range, initial_density)),
                       ("kawakita", lambda: kawakita(rho, pressure, initial_density, pressure_range))):
        try:
            out[name] = make().to_json()
        except EquationFitError as err:
            out[name] = {"error": str(err)}
    return out
