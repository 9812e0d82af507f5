"""The engines a scene script puts in scene.engines, with Python-side argument checks.

Each class is the compiled engine with keyword arguments that read like a script; numeric ranges are
checked again in C++, which raises compacta.InputError (a ValueError) naming the parameter."""
from __future__ import annotations

from dataclasses import dataclass
import numbers

import _compacta

FIELDS = list(_compacta.RECORDER_FIELDS)


@dataclass(frozen=True)
class StopAt:
    """A compaction target: relative density or upper-punch pressure [Pa]."""
    kind: str
    value: float


def density(value: float) -> StopAt:
    """Stop when the relative density reaches `value`."""
    _positive("density target", value)
    return StopAt("density", float(value))


def pressure(value: float) -> StopAt:
    """Stop when the upper punch pressure (a periodic cell: the virial pressure) reaches `value` [Pa]."""
    _positive("pressure target", value)
    return StopAt("pressure", float(value))


def packing_fraction(value: float) -> StopAt:
    """Stop when the packing fraction of a periodic cell reaches `value`."""
    _positive("packing fraction target", value)
    return StopAt("packing_fraction", float(value))


def _positive(name, value):
    if not isinstance(value, numbers.Real) or isinstance(value, bool) or not value > 0:
        raise ValueError(f"{name} must be a positive number, got {value!r}")


def _integers(**values):
    """TypeError unless every value given is an integer (not a bool); None stands for "automatic"."""
    for name, value in values.items():
        if value is not None and (not isinstance(value, numbers.Integral) or isinstance(value, bool)):
            raise TypeError(f"{name} must be an integer")


def _optional_int(value):
    return None if value is None else int(value)


def _label(label):
    if not isinstance(label, str):
        raise TypeError(f"label must be a string, got {type(label).__name__}")
    return label


class PunchController(_compacta.PunchController):
    """Moves the upper punch (or both) by `step` metres, or by `strain` x the punch gap, per step."""

    def __init__(self, step: float = 0.0, *, strain: float = 0.0, until: StopAt | list | None = None,
                 double_ended: bool = False, affine_predictor: bool = True, adaptive: bool = True,
                 label: str = ""):
        targets = [] if until is None else (list(until) if isinstance(until, (list, tuple)) else [until])
        rho = p = 0.0
        for t in targets:
            if not isinstance(t, StopAt):
                raise TypeError("until= takes compacta.density(x) or compacta.pressure(x) (or a list of them)")
            if t.kind == "density":
                rho = t.value
            else:
                p = t.value
        super().__init__(step=float(step), strain=float(strain), double_ended=bool(double_ended),
                         target_density=rho, target_pressure=p, affine_predictor=bool(affine_predictor),
                         adaptive=bool(adaptive), label=_label(label))


class IsotropicCompression(_compacta.IsotropicCompression):
    """Scales a periodic cell and every centre by 1 - strain per step (strain < 0 dilates), until a target:
    compacta.packing_fraction(x) or compacta.pressure(p) (the virial pressure [Pa]), or a list of both."""

    def __init__(self, strain: float, *, until: StopAt | list | None = None, label: str = ""):
        targets = [] if until is None else (list(until) if isinstance(until, (list, tuple)) else [until])
        phi = p = 0.0
        for t in targets:
            if not isinstance(t, StopAt) or t.kind not in ("packing_fraction", "pressure"):
                raise TypeError("until= takes compacta.packing_fraction(x) or compacta.pressure(p) (or a list)")
            if t.kind == "packing_fraction":
                phi = t.value
            else:
                p = t.value
        super().__init__(strain=float(strain), target_packing_fraction=phi, target_pressure=p, label=_label(label))


class RegularTriangulationCollider(_compacta.RegularTriangulationCollider):
    """Candidate pairs from CGAL's regular triangulation; `skin` [m] defaults to 0.3 R."""

    def __init__(self, skin: float = 0.0, *, force_grid: bool = False, check_brute_force: bool = False,
                 label: str = ""):
        super().__init__(skin=float(skin), force_grid=bool(force_grid), check_brute_force=bool(check_brute_force),
                         label=_label(label))


class QuasiStaticRelaxation(_compacta.QuasiStaticRelaxation):
    """Newton static solver: converged when |r|_inf / f_mean <= tol."""

    def __init__(self, tol: float = 1e-9, *, max_iterations: int = 1000, force_threshold: float = 1e-9,
                 max_step: float = 0.05, linear_solver: str = "cholmod", gauss_newton: bool = False,
                 min_shift: float = 1e-10, line_search: bool = True, fire_after: int = 20, label: str = ""):
        if linear_solver not in ("cholmod", "cg"):
            raise ValueError(f"linear_solver must be 'cholmod' or 'cg', got {linear_solver!r}")
        if not isinstance(max_iterations, numbers.Integral):
            raise TypeError("max_iterations must be an integer")
        super().__init__(tol=float(tol), max_iterations=int(max_iterations), force_threshold=float(force_threshold),
                         max_step=float(max_step), linear_solver=linear_solver, gauss_newton=bool(gauss_newton),
                         min_shift=float(min_shift), line_search=bool(line_search), fire_after=int(fire_after),
                         label=_label(label))


class FireRelaxation(_compacta.FireRelaxation):
    """FIRE static solver (Bitzek et al. 2006; FIRE 2.0 of Guenole et al. 2020 unless fire2=False), for
    comparison with QuasiStaticRelaxation: same energy, same criterion |r|_inf / f_mean <= tol, same stats.

    Unit masses; dt0 = dt_scale / sqrt(k_max) with k_max the largest particle stiffness (sum of F' over its
    contacts) [s], dt_max = dt_max_factor * dt0, dt_min = dt_min_factor * dt0; at most max_step R of
    displacement per particle per FIRE step; n_min, f_inc, f_dec, alpha_start, f_alpha as in FIRE.
    max_iterations: FIRE steps per scene step before ConvergenceError; None: max(200 000, 25 N) for a bed of
    N spheres (FireRelaxation.automatic_budget), since the jamming-onset increments lengthen with the bed.
    stall_window: FIRE steps without progress (no new energy low, residual not halved) before
    ConvergenceError; None: max(20 000, 2 N) (FireRelaxation.automatic_stall_window)."""

    def __init__(self, tol: float = 1e-9, *, max_iterations: int | None = None, force_threshold: float = 1e-9,
                 max_step: float = 0.05, n_min: int = 5, f_inc: float = 1.1, f_dec: float = 0.5,
                 alpha_start: float = 0.1, f_alpha: float = 0.99, dt_scale: float = 0.1,
                 dt_max_factor: float = 13.5, dt_min_factor: float = 0.02, initial_delay: int = 20,
                 stiffness_every: int = 100, fire2: bool = True, stall_window: int | None = None, label: str = ""):
        _integers(n_min=n_min, initial_delay=initial_delay, stiffness_every=stiffness_every,
                  max_iterations=max_iterations, stall_window=stall_window)
        super().__init__(tol=float(tol), max_iterations=_optional_int(max_iterations), force_threshold=float(force_threshold),
                         max_step=float(max_step), n_min=int(n_min), f_inc=float(f_inc), f_dec=float(f_dec),
                         alpha_start=float(alpha_start), f_alpha=float(f_alpha), dt_scale=float(dt_scale),
                         dt_max_factor=float(dt_max_factor), dt_min_factor=float(dt_min_factor),
                         initial_delay=int(initial_delay), stiffness_every=int(stiffness_every), fire2=bool(fire2),
                         stall_window=_optional_int(stall_window), label=_label(label))


class LbfgsRelaxation(_compacta.LbfgsRelaxation):
    """Limited-memory BFGS static solver with a backtracking line search: same energy, same criterion
    |r|_inf / f_mean <= tol and same stats as the others (stats "linear_iterations": energy evaluations).

    memory: curvature pairs kept; at most max_step R of displacement per particle per step; armijo: the
    sufficient-decrease constant.
    max_iterations: iterations per scene step before ConvergenceError; None: max(200 000, 25 N) as FIRE.
    stall_window: iterations without progress before ConvergenceError; None: max(20 000, 2 N)."""

    def __init__(self, tol: float = 1e-9, *, max_iterations: int | None = None, force_threshold: float = 1e-9,
                 max_step: float = 0.05, memory: int = 8, armijo: float = 1e-4,
                 stall_window: int | None = None, label: str = ""):
        _integers(memory=memory, max_iterations=max_iterations, stall_window=stall_window)
        super().__init__(tol=float(tol), max_iterations=_optional_int(max_iterations),
                         force_threshold=float(force_threshold), max_step=float(max_step), memory=int(memory),
                         armijo=float(armijo), stall_window=_optional_int(stall_window), label=_label(label))


class Hdf5Recorder(_compacta.Hdf5Recorder):
    """Records the requested fields every `every` steps; extra keyword `parameters` become file attributes."""

    def __init__(self, path, fields=None, *, every: int = 1, parameters: dict | None = None, label: str = ""):
        import os
        fields = FIELDS if fields is None else list(fields)
        unknown = [f for f in fields if f not in FIELDS]
        if unknown:
            raise ValueError(f"Hdf5Recorder: unknown field(s) {unknown}; known fields: {FIELDS}")
        folder = os.path.dirname(os.path.abspath(os.fspath(path)))
        if not os.path.isdir(folder):
            raise ValueError(f"Hdf5Recorder: folder {folder} does not exist")
        numbers_, texts = {}, {}
        for key, value in (parameters or {}).items():
            if isinstance(value, bool):
                numbers_[key] = float(value)
            elif isinstance(value, numbers.Real):
                numbers_[key] = float(value)
            else:
                texts[key] = str(value)
        if not isinstance(every, numbers.Integral) or every < 1:
            raise ValueError("Hdf5Recorder: every must be an integer >= 1")
        super().__init__(os.fspath(path), fields, numbers_, texts, int(every), _label(label))
