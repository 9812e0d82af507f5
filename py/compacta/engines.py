"""The engines a scene script puts in scene.engines, with Python-side argument checks.

Each class is the compiled engine with keyword arguments that read like a script. The keywords are the
fields of the engine's C++ Params struct, bound by name (e.g. compacta.FireRelaxation.Params()), and set on
it by name: the defaults are the C++ ones, written once in the struct. Numeric ranges are checked in C++,
which raises compacta.InputError (a ValueError) naming the parameter."""
from __future__ import annotations

from dataclasses import dataclass
import math
import numbers
import os
import weakref

from .compiled import require_engine
from . import writelock
from . import validation

_compacta = require_engine()  # these engines are the compiled ones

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


def params_fields(engine_class) -> list[str]:
    """The keyword parameters of an engine class: the fields of its C++ Params struct."""
    return sorted(name for name in dir(engine_class.Params) if not name.startswith("_"))


def _params(engine_class, given: dict):
    """engine_class.Params with each keyword given set on the field of that name (the C++ defaults for the
    rest). A keyword that is no field, or a value of the wrong type, is a TypeError naming it."""
    params = engine_class.Params()
    fields = params_fields(engine_class)
    for key, value in given.items():
        if key not in fields:
            raise TypeError(f"{engine_class.__name__}: unknown parameter {key!r}; "
                            f"parameters: {', '.join(fields)}, label")
        try:
            setattr(params, key, value)
        except TypeError:
            raise TypeError(f"{engine_class.__name__}: {key} cannot be {value!r} ({type(value).__name__}); "
                            f"the default is {getattr(params, key)!r}") from None
    return params


class PunchController(_compacta.PunchController):
    """Moves the upper punch (or both) by `step` metres, or by `strain_increment` x the punch gap, per step."""

    def __init__(self, step: float | None = None, *, until: StopAt | list | None = None, label: str = "",
                 **params):
        """params: strain_increment, double_ended, affine_predictor, adaptive, jamming_increment, jamming_span,
        jamming_ramp, jamming_restart, jamming_from, unjammed_fraction (PunchController.Params; doc/physics.md)."""
        # Without a density target the controller stops with an InputError once the density reaches 1.
        targets = [] if until is None else (list(until) if isinstance(until, (list, tuple)) else [until])
        for t in targets:
            if not isinstance(t, StopAt) or t.kind not in ("density", "pressure"):
                raise TypeError("until= takes compacta.density(x) or compacta.pressure(x) (or a list of them)")
            params["target_density" if t.kind == "density" else "target_pressure"] = t.value
        if step is not None:
            params["step"] = step
        for key in ("step", "strain_increment"):  # NaN would otherwise read as "not given" in the C++ check
            value = params.get(key)
            if isinstance(value, numbers.Real) and not math.isfinite(value):
                raise ValueError(f"PunchController: {key} must be finite, got {value!r}")
        super().__init__(_params(_compacta.PunchController, params), _label(label))


class PunchWithdrawal(_compacta.PunchWithdrawal):
    """Raises the upper punch by `step` metres per step until it carries no force (springback after a
    compaction); `done` is True then."""

    def __init__(self, step: float, *, label: str = "", **params):
        """params: affine_predictor, adaptive (PunchWithdrawal.Params)."""
        params["step"] = step
        super().__init__(_params(_compacta.PunchWithdrawal, params), _label(label))


class IsotropicCompression(_compacta.IsotropicCompression):
    """Scales a periodic cell and every centre by 1 - strain per step (strain < 0 dilates), until a target:
    compacta.packing_fraction(x) or compacta.pressure(p) (the virial pressure [Pa]), or a list of both."""

    def __init__(self, strain: float, *, until: StopAt | list | None = None, label: str = ""):
        targets = [] if until is None else (list(until) if isinstance(until, (list, tuple)) else [until])
        params = {"strain": strain}
        for t in targets:
            if not isinstance(t, StopAt) or t.kind not in ("packing_fraction", "pressure"):
                raise TypeError("until= takes compacta.packing_fraction(x) or compacta.pressure(p) (or a list)")
            params["target_packing_fraction" if t.kind == "packing_fraction" else "target_pressure"] = t.value
        super().__init__(_params(_compacta.IsotropicCompression, params), _label(label))


class NeighbourCollider(_compacta.NeighbourCollider):
    """Candidate pairs within R_i + R_j + skin, from a cell grid (search="grid", the default) or from CGAL's
    regular triangulation (search="triangulation"): the same pairs; `skin` [m] defaults to 0.3 R."""

    def __init__(self, skin: float | None = None, *, label: str = "", **params):
        """params: search, check_brute_force (NeighbourCollider.Params)."""
        if skin is not None:
            params["skin"] = skin
        super().__init__(_params(_compacta.NeighbourCollider, params), _label(label))


class NewtonRelaxation(_compacta.NewtonRelaxation):
    """Newton static solver: converged when `|r|_inf / f_mean <= tol`."""

    def __init__(self, tol: float | None = None, *, label: str = "", **params):
        """params: max_iterations, force_threshold, max_step, linear_solver, gauss_newton, min_shift,
        line_search, fire_after (NewtonRelaxation.Params)."""
        if tol is not None:
            params["tol"] = tol
        if params.get("linear_solver", "cholmod") not in ("cholmod", "cg"):
            raise ValueError(f"linear_solver must be 'cholmod' or 'cg', got {params['linear_solver']!r}")
        _integers(max_iterations=params.get("max_iterations"), fire_after=params.get("fire_after"))
        super().__init__(_params(_compacta.NewtonRelaxation, params), _label(label))


class FireRelaxation(_compacta.FireRelaxation):
    """FIRE static solver (Bitzek et al. 2006; FIRE 2.0 of Guenole et al. 2020 unless fire2=False), one of the
    three behind the same interface (LbfgsRelaxation is the default of compacta compact): same energy, same
    criterion `|r|_inf / f_mean <= tol`, same stats.

    Unit masses; dt0 = dt_scale / sqrt(k_max) with k_max the largest particle stiffness (sum of F' over its
    contacts) [s], dt_max = dt_max_factor * dt0, dt_min = dt_min_factor * dt0; at most max_step R of
    displacement per particle per FIRE step; n_min, f_inc, f_dec, alpha_start, f_alpha as in FIRE.
    max_iterations: FIRE steps per scene step before ConvergenceError; None: max(1 000 000, 25 N) for a bed of
    N spheres (FireRelaxation.automatic_budget), since the jamming-onset increments lengthen with the bed.
    stall_window: FIRE steps without progress (no new energy low, residual not halved) before
    ConvergenceError; None: max(20 000, 2 N) (FireRelaxation.automatic_stall_window)."""

    def __init__(self, tol: float | None = None, *, label: str = "", **params):
        """params: the fields of FireRelaxation.Params (max_iterations, force_threshold, max_step, n_min,
        f_inc, f_dec, alpha_start, f_alpha, dt_scale, dt_max_factor, dt_min_factor, initial_delay,
        stiffness_every, fire2, stall_window)."""
        if tol is not None:
            params["tol"] = tol
        _integers(**{k: params.get(k) for k in ("n_min", "initial_delay", "stiffness_every", "max_iterations",
                                                  "stall_window")})
        super().__init__(_params(_compacta.FireRelaxation, params), _label(label))


class LbfgsRelaxation(_compacta.LbfgsRelaxation):
    """Limited-memory BFGS static solver with a backtracking line search: same energy, same criterion
    `|r|_inf / f_mean <= tol` and same stats as the others (stats "energy_evaluations" counts the line search).

    memory: curvature pairs kept; at most max_step R of displacement per particle per step; armijo: the
    sufficient-decrease constant.
    max_iterations: iterations per scene step before ConvergenceError; None: max(1 000 000, 25 N) as FIRE.
    stall_window: iterations without progress before ConvergenceError; None: max(20 000, 2 N)."""

    def __init__(self, tol: float | None = None, *, label: str = "", **params):
        """params: max_iterations, force_threshold, max_step, memory, armijo, stall_window
        (LbfgsRelaxation.Params)."""
        if tol is not None:
            params["tol"] = tol
        _integers(**{k: params.get(k) for k in ("memory", "max_iterations", "stall_window")})
        super().__init__(_params(_compacta.LbfgsRelaxation, params), _label(label))


class GradientFlowRelaxation(_compacta.GradientFlowRelaxation):
    """The quasi-static reference: overdamped gradient flow dx/dt = -grad(energy), explicit Euler at
    dt = dt_scale / k_max (k_max the stiffest particle), every step scaled so no particle moves more than
    max_step R (a uniform scaling keeps the path). Same criterion `|r|_inf / f_mean <= tol` and stats as the
    other solvers ("energy_evaluations" counts the rejected steps too). Slow: for checking the others on small
    beds (bench/path_study.py).

    max_iterations: Euler steps per scene step before ConvergenceError; None: max(2 000 000, 250 N).
    stall_window: steps without progress before ConvergenceError; None: max(200 000, 20 N)."""

    def __init__(self, tol: float | None = None, *, label: str = "", **params):
        """params: max_iterations, force_threshold, max_step (default 0.01), dt_scale (0.5), stiffness_every,
        stall_window (GradientFlowRelaxation.Params)."""
        if tol is not None:
            params["tol"] = tol
        _integers(**{k: params.get(k) for k in ("stiffness_every", "max_iterations", "stall_window")})
        super().__init__(_params(_compacta.GradientFlowRelaxation, params), _label(label))


class Hdf5Recorder(_compacta.Hdf5Recorder):
    """Records the requested fields (default: every field it knows) every `every` steps to `path`; the
    `parameters` given become /parameters attributes of the file (numbers as floats, the rest as text).
    append: continue the existing recording at `path` (prepared by compacta.resume), keeping its header."""

    def __init__(self, path, fields=None, *, every: int = 1, parameters: dict | None = None, append: bool = False,
                 label: str = ""):
        fields = list(_compacta.Hdf5Recorder.Params().fields if fields is None else fields)
        unknown = [f for f in fields if f not in FIELDS]
        if unknown:
            raise ValueError(f"Hdf5Recorder: unknown field(s) {unknown}; known fields: {FIELDS}")
        if not fields:
            raise ValueError(f"Hdf5Recorder: fields is empty; record at least one of {FIELDS}")
        validation.output_path(path, "Hdf5Recorder: path")
        if not append:
            validation.not_foreign(path, "Hdf5Recorder: path")
        key = os.path.realpath(os.fspath(path))
        other = _RECORDING.get(key)
        if other is not None and other() is not None and not other()._closed:
            raise ValueError(f"Hdf5Recorder: another recorder of this process already writes {path}; give "
                             f"each recorder its own file")
        numbers_, texts = {}, {}
        for name, value in (parameters or {}).items():
            if isinstance(value, numbers.Real):  # bool included: written as 1.0 or 0.0
                numbers_[name] = float(value)
            else:
                texts[name] = str(value)
        if not isinstance(every, numbers.Integral) or every < 1:
            raise ValueError("Hdf5Recorder: every must be an integer >= 1")
        params = _params(_compacta.Hdf5Recorder,
                         dict(path=os.fspath(path), fields=fields, numbers=numbers_, texts=texts,
                              append=bool(append)))
        # The write lock is held from here until close() (or until this recorder is collected, or the
        # process ends): another process's recorder or `compacta resume` of the same file is refused.
        lock = writelock.acquire(path, "Hdf5Recorder: path")
        try:
            super().__init__(params, int(every), _label(label))
        except BaseException:
            lock.release()
            raise
        self._closed = False
        self._release_lock = weakref.finalize(self, lock.release)
        _RECORDING[key] = weakref.ref(self)

    def close(self):
        """Closes the file (a later run would start it anew); another recorder may then write the path."""
        self._closed = True
        super().close()
        self._release_lock()


_RECORDING = {}  # realpath -> weakref of the recorder writing it, so that two recorders never share a file
