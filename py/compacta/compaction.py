"""A die compaction from a bed to a target density: what `compacta compact` and the scenes run."""
from __future__ import annotations

import dataclasses
import sys
import time
import inspect

from . import parameters
from .compiled import require_engine
from .bed import Bed
from .engines import (FireRelaxation, GradientFlowRelaxation, Hdf5Recorder, LbfgsRelaxation, PunchController,
                      NewtonRelaxation, NeighbourCollider, density)
from .scene import Scene
from .steps import last_step
from .validation import OVERLAP_MODEL_LIMIT

_compacta = require_engine()  # this module needs the compiled engine

CURVE_HEADER = (f"{'step':>5} {'rho':>7} {'sigma_up[Pa]':>12} {'sigma_low[Pa]':>13} {'die_p[Pa]':>10} "
                f"{'iter':>4} {'residual':>9} {'time[s]':>8}")


# The settings of a compaction, each named once. Most are engine parameters: their defaults, ranges and docs are
# the C++ declaration's (compacta.parameters), so a scene script that builds the same engines with their defaults
# takes the path `compacta compact` takes. The setting's name is the recording's /parameters attribute and,
# with dashes, the CLI option.
ENGINE_SETTINGS = {  # setting: (engine class, its field)
    "strain_increment": (PunchController, "strain_increment"),
    "jamming_increment": (PunchController, "jamming_increment"),
    "jamming_span": (PunchController, "jamming_span"),
    "jamming_ramp": (PunchController, "jamming_ramp"),
    "jamming_restart": (PunchController, "jamming_restart"),
    "jamming_from": (PunchController, "jamming_from"),
    "unjammed_fraction": (PunchController, "unjammed_fraction"),
    "double_ended": (PunchController, "double_ended"),
    "rho_max": (PunchController, "target_density"),
    "tol": (LbfgsRelaxation, "tol"),  # every solver's tol has the same declaration (SolverParameters.hpp)
    "max_iterations": (LbfgsRelaxation, "max_iterations"),  # None: the solver's automatic budget
    "linear_solver": (NewtonRelaxation, "linear_solver"),
    "neighbours": (NeighbourCollider, "search"),
}
# The settings that are no engine parameter: which engines to build, how the die wall bends, and what to record.
# (rho_max is the punch's target_density, but a compaction needs one: its default is the study's.)
SOLVERS = {"lbfgs": LbfgsRelaxation, "fire": FireRelaxation, "newton": NewtonRelaxation,
           "gradient_flow": GradientFlowRelaxation}
COMPACTION_DEFAULTS = {
    "rho_max": 0.85,  # stop at this relative density
    "relaxation": "lbfgs",  # the static solver (SOLVERS): L-BFGS is the fastest on the study's beds
                            # (studies/performance.md)
    "die_curvature": False,  # concave die wall radius correction (Scene.die)
    "fields": tuple(_compacta.RECORDER_FIELDS),  # every field the recorder knows
    "record_every": 1,
}


def setting_declaration(name: str) -> dict:
    """The C++ declaration of an engine setting (compacta.parameters.field)."""
    engine, field_name = ENGINE_SETTINGS[name]
    return parameters.field(engine, field_name)


def _settings_fields():
    fields = []
    for name in ENGINE_SETTINGS:
        default = COMPACTION_DEFAULTS.get(name, setting_declaration(name)["default"])
        fields.append((name, object, dataclasses.field(default=default)))
    for name, default in COMPACTION_DEFAULTS.items():
        if name not in ENGINE_SETTINGS:
            fields.append((name, object, dataclasses.field(default=default)))
    return fields


CompactionSettings = dataclasses.make_dataclass("CompactionSettings", _settings_fields())
CompactionSettings.__module__ = __name__
CompactionSettings.ENGINE_SETTINGS = tuple(ENGINE_SETTINGS)
CompactionSettings.declaration = staticmethod(setting_declaration)  # what validation.compaction checks against
CompactionSettings.__doc__ = ("The settings of a compaction (what `compacta compact` takes): "
                              + ", ".join(f"{f.name} = {f.default!r}" for f in dataclasses.fields(CompactionSettings))
                              + ". The engine settings' defaults are the engines' own (ENGINE_SETTINGS).")


def law_from(name: str, *, m: float = 5.0, kappa: float = 245e9, E: float = 10e9, nu: float = 0.3):
    """The contact law a CLI or campaign names: 'hertz' (E, nu) or 'storakers' (kappa, m)."""
    if name == "hertz":
        return _compacta.HertzElastic(E=E, nu=nu)
    if name == "storakers":
        return _compacta.StorakersPlastic(kappa=kappa, m=m)
    raise ValueError(f"unknown law {name!r}: choose 'hertz' or 'storakers'")


def law_defaults() -> dict:
    """The keyword defaults of law_from (m, kappa, E, nu), which the CLI and the campaign table take."""
    return {name: p.default for name, p in inspect.signature(law_from).parameters.items()
            if p.default is not inspect.Parameter.empty}


def relaxation_engine(settings: CompactionSettings):
    """The static solver a setting names; all stop at the same criterion (pkg/relax/Convergence.hpp)."""
    if settings.relaxation not in SOLVERS:
        raise ValueError(f"relaxation must be one of {', '.join(map(repr, SOLVERS))}, got {settings.relaxation!r}")
    solver = SOLVERS[settings.relaxation]
    given = {"max_iterations": settings.max_iterations} if settings.max_iterations is not None else {}
    if "linear_solver" in parameters.names(solver):
        given["linear_solver"] = settings.linear_solver
    return solver(tol=settings.tol, label="relax", **given)


def punch_engine(settings: CompactionSettings):
    """The punch a setting names: its increment, jamming schedule, direction and density target."""
    given = {field_name: getattr(settings, name) for name, (engine, field_name) in ENGINE_SETTINGS.items()
             if engine is PunchController and name != "rho_max"}
    return PunchController(until=density(settings.rho_max), label="punch", **given)


def collider_engine(settings: CompactionSettings):
    """The candidate-pair search a setting names; both give every pair within the skin."""
    return NeighbourCollider(search=settings.neighbours, label="collider")


def recorded_settings(settings: CompactionSettings) -> dict:
    """A compaction's settings as its recording's /parameters attributes: every setting under its own name
    (flags as 0 or 1; an automatic max_iterations left out), the recorder's fields and interval aside."""
    attrs = {}
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        if f.name in ("fields", "record_every") or value is None:
            continue
        attrs[f.name] = int(value) if isinstance(value, bool) else value
    return attrs


def build_scene(bed: Bed, law, settings: CompactionSettings | None = None, out: str | None = None,
                parameters: dict | None = None, append: bool = False) -> Scene:
    """The reference engine list: punch, collider, relaxation, recorder (if out is given; append: continue
    the recording out, whose header stays as it is, as compacta.resume does)."""
    settings = settings or CompactionSettings()
    scene = Scene.die(bed, law, die_curvature=settings.die_curvature)
    engines = [
        punch_engine(settings),
        collider_engine(settings),
        relaxation_engine(settings),
    ]
    if out is not None:
        attrs = recorded_settings(settings)
        attrs.update({"radius": bed.radius, "die_diameter": bed.die_diameter, "bed_method": bed.method,
                      "initial_density": bed.relative_density()})  # compacta.resume replays the schedule from it
        if bed.seed is not None:
            attrs["seed"] = bed.seed
        for key in ("radius_spread", "radius_distribution"):  # a polydisperse deposition
            if key in bed.info:
                attrs[key] = bed.info[key]
        attrs.update(parameters or {})
        engines.append(Hdf5Recorder(out, list(settings.fields), every=settings.record_every, parameters=attrs,
                                    append=append, label="recorder"))
    scene.engines = engines
    return scene


def punch_steps(scene: Scene, *, max_steps: int = 1_000_000):
    """Advances the scene one step at a time until the engine labelled "punch" is done, an engine stops the
    run or max_steps have run; yields the scene after each step, whose relaxation and measure() are then that
    step's. A ConvergenceError propagates from the step that raised it."""
    steps = 0
    while not scene["punch"].done and steps < max_steps:
        if not scene.advance():
            return
        steps += 1
        yield scene


class SolverWork:
    """What the static solves of a run cost: the per-step solver stats (scene.relaxation) summed over the
    steps added, and the most iterations one step took."""

    KEYS = ("iterations", "fire_iterations", "energy_evaluations", "linear_solves", "cg_iterations",
            "collider_rebuilds", "seconds",
            "assembly_seconds", "factor_seconds", "linear_solve_seconds", "collider_seconds")

    def __init__(self):
        self.totals = dict.fromkeys(self.KEYS, 0)
        self.worst_iterations = 0

    def add(self, relaxation: dict):
        for key in self.KEYS:
            self.totals[key] += relaxation[key]
        self.worst_iterations = max(self.worst_iterations, relaxation["iterations"])

    @property
    def solver_iterations(self) -> int:
        """Newton iterations plus the FIRE steps it handed over, FIRE steps, or L-BFGS iterations."""
        return self.totals["iterations"] + self.totals["fire_iterations"]


def run_compaction(scene: Scene, *, echo=sys.stdout, max_steps: int = 1_000_000) -> dict:
    """Runs the scene until the punch is done, printing the compaction curve; returns a summary."""
    start = time.perf_counter()
    if echo:
        print(CURVE_HEADER, file=echo, flush=True)
    steps = 0
    work = SolverWork()
    punch = scene["punch"]
    cut_reported = punch.schedule_cut_at > 0  # a resumed run reported its cut before
    largest = {"max_overlap_ratio": 0.0, "max_overlap_density": None}
    for _ in punch_steps(scene, max_steps=max_steps):
        steps += 1
        work.add(scene.relaxation)
        overlap = scene.relaxation["max_overlap_ratio"]
        if overlap > largest["max_overlap_ratio"]:
            if largest["max_overlap_density"] is None and overlap > OVERLAP_MODEL_LIMIT:
                largest["max_overlap_density"] = scene.measure()["density"]
            largest["max_overlap_ratio"] = overlap
        if echo:
            m, r = scene.measure(), scene.relaxation
            print(f"{last_step(scene):5d} {m['density']:7.4f} {m['sigma_upper']:12.4e} {m['sigma_lower']:13.4e} "
                  f"{m['die_pressure']:10.3e} {r['iterations']:4d} {r['residual']:9.2e} {r['seconds']:8.3f}",
                  file=echo, flush=True)
            if not cut_reported and punch.schedule_cut_at > 0:
                cut_reported = True
                print(f"note: step {last_step(scene)} failed at the jamming schedule's fine increment and at half of "
                      f"it, so it took the nominal increment from rho = {punch.schedule_cut_at:.4f}: "
                      f"the schedule ends there, and this run's jamming onset and theta are the uniform path's "
                      f"(studies/accuracy.md)", file=echo, flush=True)
    return {"steps": steps, "seconds": time.perf_counter() - start, "final": scene.measure(),
            "collider": scene["collider"].stats, "solver": dict(work.totals, worst_iterations=work.worst_iterations),
            **largest}
