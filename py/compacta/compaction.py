"""A die compaction from a bed to a target density: what `compacta compact` and the scenes run."""
from __future__ import annotations

import sys
import time

from .compiled import require_engine
from . import laws
from .bed import Bed
from .engines import Hdf5Recorder
from .scene import Scene
from .settings import CompactionSettings, collider_engine, punch_engine, relaxation_engine  # noqa: F401 (re-exported)
from .steps import last_step
from .validation import OVERLAP_MODEL_LIMIT

_compacta = require_engine()  # this module needs the compiled engine

CURVE_HEADER = (f"{'step':>5} {'rho':>7} {'sigma_up[Pa]':>12} {'sigma_low[Pa]':>13} {'die_p[Pa]':>10} "
                f"{'iter':>4} {'residual':>9} {'time[s]':>8}")


def law_from(name: str, **values):
    """The contact law a CLI or campaign names, e.g. law_from('hertz', E=, nu=) or law_from('storakers', kappa=,
    m=), the declared defaults for parameters left out (compacta.laws, the registry of laws)."""
    return laws.make(name, **values)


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
        # The recorder writes the settings the engines carry and the bed (settings.scene_parameters), and
        # `parameters` besides; relaxation is the solver's name there.
        engines.append(Hdf5Recorder(out, list(settings.fields), every=settings.record_every,
                                    parameters=dict(parameters or {}), append=append, label="recorder"))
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
