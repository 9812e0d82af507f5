"""The settings of a die compaction, each named once, and the way between them and a scene's engines.

Most settings are engine parameters (ENGINE_SETTINGS): their defaults, ranges and docs are the C++
declaration's (compacta.parameters), so the engines a scene script builds with their defaults take the path
`compacta compact` takes. The rest (COMPACTION_DEFAULTS) say which engines to build, how the die wall bends and
what to record. A setting's name is its recording attribute under /parameters and, with dashes, its CLI option.

Both ways go through this module: the engines a CompactionSettings names (punch_engine, collider_engine,
relaxation_engine), and the settings an engine list carries (scene_parameters), which the recorder of any scene
writes under /parameters. So a scene script and `compacta compact` with the same settings record the same
/parameters, and `compacta resume` reads them back."""
from __future__ import annotations

import dataclasses

from . import parameters
from .compiled import require_engine
from .engines import (FireRelaxation, GradientFlowRelaxation, LbfgsRelaxation, NeighbourCollider, NewtonRelaxation,
                      PunchController, density)

_compacta = require_engine()  # the settings' defaults are the compiled engines'

# The settings that are engine parameters: setting -> (engine class, its field). The solver's settings are every
# solver's fields of that name, declared once for all of them (pkg/relax/SolverParameters.hpp); a solver without
# one (linear_solver is Newton's) leaves it at its default.
PUNCH, SOLVER, COLLIDER = "punch", "solver", "collider"
ENGINE_SETTINGS = {  # in the order of compacta compact --help: the target, the punch's path, the solver, the search
    "rho_max": (PunchController, "target_density"),
    "strain_increment": (PunchController, "strain_increment"),
    "jamming_increment": (PunchController, "jamming_increment"),
    "jamming_span": (PunchController, "jamming_span"),
    "jamming_ramp": (PunchController, "jamming_ramp"),
    "jamming_restart": (PunchController, "jamming_restart"),
    "jamming_from": (PunchController, "jamming_from"),
    "unjammed_fraction": (PunchController, "unjammed_fraction"),
    "double_ended": (PunchController, "double_ended"),
    "tol": (LbfgsRelaxation, "tol"),
    "max_iterations": (LbfgsRelaxation, "max_iterations"),  # None: the solver's automatic budget
    "linear_solver": (NewtonRelaxation, "linear_solver"),
    "neighbours": (NeighbourCollider, "search"),
}
_ROLE = {PunchController: PUNCH, LbfgsRelaxation: SOLVER, NewtonRelaxation: SOLVER, NeighbourCollider: COLLIDER}
# The static solvers by the name the relaxation setting gives them.
SOLVERS = {"lbfgs": LbfgsRelaxation, "fire": FireRelaxation, "newton": NewtonRelaxation,
           "gradient_flow": GradientFlowRelaxation}
# The settings that are no engine parameter (and rho_max, the punch's target_density, which a compaction needs).
COMPACTION_DEFAULTS = {
    "rho_max": 0.85,  # stop at this relative density: the study's
    "relaxation": "lbfgs",  # the static solver (SOLVERS): L-BFGS is the fastest on the study's beds
                            # (studies/performance.md)
    "die_curvature": False,  # concave die wall radius correction (Scene.die)
    "fields": tuple(_compacta.RECORDER_FIELDS),  # every field the recorder knows
    "record_every": 1,
}
# Settings of a recording that are not written under /parameters by the settings' names.
NOT_RECORDED = ("fields", "record_every")  # the recorder writes its fields itself


def setting_declaration(name: str) -> dict:
    """The C++ declaration of an engine setting (compacta.parameters.field)."""
    engine, field_name = ENGINE_SETTINGS[name]
    return parameters.field(engine, field_name)


def _settings_fields():
    names = list(ENGINE_SETTINGS) + [n for n in COMPACTION_DEFAULTS if n not in ENGINE_SETTINGS]
    return [(name, object, dataclasses.field(
        default=COMPACTION_DEFAULTS[name] if name in COMPACTION_DEFAULTS else setting_declaration(name)["default"]))
        for name in names]


CompactionSettings = dataclasses.make_dataclass("CompactionSettings", _settings_fields())
CompactionSettings.__module__ = __name__
CompactionSettings.__doc__ = ("The settings of a compaction (what `compacta compact` takes): "
                              + ", ".join(f"{f.name} = {f.default!r}" for f in dataclasses.fields(CompactionSettings))
                              + ". The engine settings' defaults are the engines' own (ENGINE_SETTINGS).")
CompactionSettings.ENGINE_SETTINGS = tuple(ENGINE_SETTINGS)
CompactionSettings.declaration = staticmethod(setting_declaration)  # what validation.compaction checks against


def _role_settings(role: str) -> dict:
    return {name: field for name, (engine, field) in ENGINE_SETTINGS.items() if _ROLE[engine] == role}


def relaxation_engine(settings):
    """The static solver a setting names; all stop at the same criterion (pkg/relax/Convergence.hpp)."""
    if settings.relaxation not in SOLVERS:
        raise ValueError(f"relaxation must be one of {', '.join(map(repr, SOLVERS))}, got {settings.relaxation!r}")
    solver = SOLVERS[settings.relaxation]
    known = parameters.names(solver)
    given = {field: getattr(settings, name) for name, field in _role_settings(SOLVER).items()
             if field in known and getattr(settings, name) is not None}
    return solver(label="relax", **given)


def punch_engine(settings):
    """The punch a setting names: its increment, jamming schedule, direction and density target."""
    given = {field: getattr(settings, name) for name, field in _role_settings(PUNCH).items() if name != "rho_max"}
    return PunchController(until=density(settings.rho_max), label="punch", **given)


def collider_engine(settings):
    """The candidate-pair search a setting names; both give every pair within the skin."""
    return NeighbourCollider(label="collider", **{field: getattr(settings, name)
                                                  for name, field in _role_settings(COLLIDER).items()})


def _role_of(engine):
    """(PUNCH, COLLIDER or SOLVER, and a solver's SOLVERS name) for an engine of the reference list, built from
    the compiled class or its Python one; (None, None) for any other engine."""
    if isinstance(engine, _compacta.PunchController):
        return PUNCH, None
    if isinstance(engine, _compacta.NeighbourCollider):
        return COLLIDER, None
    for name, solver in SOLVERS.items():
        if isinstance(engine, solver.__mro__[1]):  # the compiled solver the Python class wraps
            return SOLVER, name
    return None, None


def engine_settings(engines) -> dict:
    """The settings an engine list carries, by their names: those of its PunchController, of its static solver
    (and `relaxation`, the solver's name) and of its NeighbourCollider. A solver without a setting's field, and
    an unset optional, leave it out."""
    found = {}
    for engine in engines:
        role, solver_name = _role_of(engine)
        if role is None:
            continue
        if solver_name is not None:
            found.setdefault("relaxation", solver_name)
        known = parameters.names(type(engine))
        for name, field in _role_settings(role).items():
            value = getattr(engine.params, field) if field in known else None
            if value is not None:
                found.setdefault(name, value)
    return found


def scene_parameters(scene, engines) -> dict:
    """What a recording of `scene` run by `engines` holds under /parameters besides the recorder's own header:
    the engine settings (engine_settings), the die wall's curvature, and the bed the scene
    was built from (Scene.die): radius, die_diameter, bed_method, initial_density (compacta.resume replays the
    jamming schedule from it), its seed and polydispersity."""
    attrs = dict(engine_settings(engines))
    attrs["die_curvature"] = bool(getattr(scene, "die_curvature", False))
    bed = getattr(scene, "bed", None)
    if bed is not None:
        attrs.update({"radius": bed.radius, "die_diameter": bed.die_diameter, "bed_method": bed.method,
                      "initial_density": bed.relative_density()})
        if bed.seed is not None:
            attrs["seed"] = bed.seed
        for key in ("radius_spread", "radius_distribution"):  # a polydisperse deposition
            if key in bed.info:
                attrs[key] = bed.info[key]
    return attrs
