"""The engines a scene script puts in scene.engines.

Each class is the compiled engine with keyword arguments that read like a script. The keywords are the fields
of the engine's C++ Params struct, declared there once with their defaults, ranges and docs
(core/Parameters.hpp), and set on it by name (compacta.parameters): a wrong type is a TypeError and a value out
of range a compacta.InputError (a ValueError), each naming the parameter. Each class's docstring lists its
parameters from that declaration."""
from __future__ import annotations

from dataclasses import dataclass
import numbers
import os
import weakref

from .compiled import require_engine
from . import parameters, validation, writelock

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


def _label(label):
    if not isinstance(label, str):
        raise TypeError(f"label must be a string, got {type(label).__name__}")
    return label


def params_fields(engine_class) -> list[str]:
    """The keyword parameters of an engine class: the declared fields of its C++ Params struct, sorted (for a
    compiled class whose Params has no declaration, such as the deposition's, its bound fields)."""
    if hasattr(engine_class.Params, "declaration"):
        return sorted(parameters.names(engine_class))
    return sorted(name for name in dir(engine_class.Params) if not name.startswith("_"))


def _described(cls):
    """cls with the declared parameters of its compiled engine appended to its docstring."""
    cls.__doc__ = (cls.__doc__ or "").rstrip() + "\n\n" + parameters.docstring(cls.__mro__[1])
    return cls


@_described
class PunchController(_compacta.PunchController):
    """Moves the upper punch (or both) by `strain_increment` x the punch gap per step, on the jamming schedule
    through the onset (the reference path, the defaults), or by a fixed `step` in metres; until= stops it at a
    density or pressure target."""

    def __init__(self, step: float | None = None, *, until: StopAt | list | None = None, label: str = "",
                 **params):
        # Without a density target the controller stops with an InputError once the density reaches 1.
        targets = [] if until is None else (list(until) if isinstance(until, (list, tuple)) else [until])
        for t in targets:
            if not isinstance(t, StopAt) or t.kind not in ("density", "pressure"):
                raise TypeError("until= takes compacta.density(x) or compacta.pressure(x) (or a list of them)")
            params["target_density" if t.kind == "density" else "target_pressure"] = t.value
        if step is not None:
            params["step"] = step
        if params.get("step") and "strain_increment" in params:  # the fixed step would silently win
            raise ValueError("PunchController: give either step (metres) or strain_increment (a fraction of the "
                             "gap), not both: a fixed step replaces the strain increment and the jamming schedule")
        super().__init__(parameters.build(_compacta.PunchController, params), _label(label))


@_described
class PunchWithdrawal(_compacta.PunchWithdrawal):
    """Raises the upper punch by `step` metres per step until it carries no force (springback after a
    compaction); `done` is True then."""

    def __init__(self, step: float, *, label: str = "", **params):
        params["step"] = step
        super().__init__(parameters.build(_compacta.PunchWithdrawal, params), _label(label))


@_described
class IsotropicCompression(_compacta.IsotropicCompression):
    """Scales a periodic cell and every centre by 1 - strain per step (strain < 0 dilates), until a target:
    compacta.packing_fraction(x) or compacta.pressure(p) (the virial pressure [Pa]), or a list of both."""

    def __init__(self, strain: float, *, until: StopAt | list | None = None, label: str = "", **params):
        targets = [] if until is None else (list(until) if isinstance(until, (list, tuple)) else [until])
        params["strain"] = strain
        for t in targets:
            if not isinstance(t, StopAt) or t.kind not in ("packing_fraction", "pressure"):
                raise TypeError("until= takes compacta.packing_fraction(x) or compacta.pressure(p) (or a list)")
            params["target_packing_fraction" if t.kind == "packing_fraction" else "target_pressure"] = t.value
        super().__init__(parameters.build(_compacta.IsotropicCompression, params), _label(label))


@_described
class NeighbourCollider(_compacta.NeighbourCollider):
    """Candidate pairs within R_i + R_j + skin, from a cell grid (search="grid", the default) or from CGAL's
    regular triangulation (search="triangulation"): the same pairs; `skin` [m] defaults to 0.3 R."""

    def __init__(self, skin: float | None = None, *, label: str = "", **params):
        if skin is not None:
            params["skin"] = skin
        super().__init__(parameters.build(_compacta.NeighbourCollider, params), _label(label))


def _solver(compiled, summary: str):
    """The Python class of a compiled static solver: the tolerance as its first argument, the other declared
    fields as keywords. Every solver stops at the same criterion `|r|_inf / f_mean <= tol` and reports the same
    stats (scene.relaxation)."""
    def __init__(self, tol: float | None = None, *, label: str = "", **params):
        if tol is not None:
            params["tol"] = tol
        compiled.__init__(self, parameters.build(compiled, params), _label(label))

    cls = type(compiled.__name__, (compiled,), {"__init__": __init__, "__doc__": summary, "__module__": __name__})
    return _described(cls)


NewtonRelaxation = _solver(_compacta.NewtonRelaxation, """Newton static solver with a Levenberg-Marquardt shift and
    a line search; FIRE finishes a solve Newton crawls through (fire_after).""")

FireRelaxation = _solver(_compacta.FireRelaxation, """FIRE static solver (Bitzek et al. 2006; FIRE 2.0 of Guenole
    et al. 2020 unless fire2=False), unit masses, dt0 = dt_scale / sqrt(k_max) with k_max the largest particle
    stiffness (the sum of F' over its contacts), at most max_step R of displacement per particle per step. The
    budget and the stall window default to automatic_budget(N) = max(1 000 000, 25 N) and
    automatic_stall_window(N) = max(20 000, 2 N), since the jamming-onset increments lengthen with the bed.""")

LbfgsRelaxation = _solver(_compacta.LbfgsRelaxation, """Limited-memory BFGS static solver with a backtracking line
    search (stats "energy_evaluations" counts the line search): the default of compacta compact. Budget and stall
    window as FireRelaxation's.""")

GradientFlowRelaxation = _solver(_compacta.GradientFlowRelaxation, """The quasi-static reference: overdamped gradient
    flow dx/dt = -grad(energy), explicit Euler at dt = dt_scale / k_max (k_max the stiffest particle), every step
    scaled so no particle moves more than max_step R (a uniform scaling keeps the path); "energy_evaluations"
    counts the rejected steps too. Slow: for checking the others on small beds (bench/path_study.py). Budget
    max(2 000 000, 250 N), stall window max(200 000, 20 N).""")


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
        numbers_, texts = _attribute_maps(parameters or {})
        if not isinstance(every, numbers.Integral) or every < 1:
            raise ValueError("Hdf5Recorder: every must be an integer >= 1")
        params = _compacta.Hdf5Recorder.Params()
        params.path, params.fields, params.numbers, params.texts = os.fspath(path), fields, numbers_, texts
        params.append = bool(append)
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

    def set_scene_parameters(self, attributes: dict):
        """The /parameters attributes the scene's engines and bed describe (compacta.settings.scene_parameters),
        written before the recorder's own `parameters`; without effect once the file is open."""
        super().set_scene_parameters(*_attribute_maps(attributes))

    def close(self):
        """Closes the file (a later run would start it anew); another recorder may then write the path."""
        self._closed = True
        super().close()
        self._release_lock()


def _attribute_maps(attributes: dict):
    """/parameters attributes as the recorder takes them: numbers (bool included, as 1.0 or 0.0) and texts."""
    numbers_, texts = {}, {}
    for name, value in attributes.items():
        if isinstance(value, numbers.Real):
            numbers_[name] = float(value)
        else:
            texts[name] = str(value)
    return numbers_, texts


_RECORDING = {}  # realpath -> weakref of the recorder writing it, so that two recorders never share a file
