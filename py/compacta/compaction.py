"""A die compaction from a bed to a target density: what `compacta compact` and the scenes run."""
from __future__ import annotations

from dataclasses import dataclass
import sys
import time
import inspect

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


@dataclass
class CompactionSettings:
    strain_increment: float = 1.6e-2  # punch increment, a fraction of the current gap (studies/accuracy.md); the
                                      # recording's /parameters@strain_increment
    jamming_increment: float = 1e-3  # increment from the start until the bed has stayed jammed over jamming_span
                                     # (PunchController's schedule; 0: none), studies/physics_validation.md
    jamming_span: float = 0.0     # density span past the jamming onset kept at jamming_increment
    jamming_ramp: float = 10 ** 0.1  # then the increment grows by this per jammed step to strain_increment:
                                     # ten states per decade of rho - rho_c (PunchController)
    jamming_restart: bool = True  # an unjammed state past the span takes the fine increment again
    jamming_from: float = 0.0     # the schedule's fine steps start at this density (0: at the first step)
    unjammed_fraction: float = 0.05  # a state is unjammed when no overlap gamma/(2R) exceeds this fraction of its
                                     # step's strain (PunchController; 0: the solvers' 1e-9), doc/physics.md
    rho_max: float = 0.85         # stop at this relative density
    tol: float = _compacta.DEFAULT_TOLERANCE  # |r|_inf / f_mean (pkg/relax/Convergence.hpp)
    linear_solver: str = "cholmod"
    relaxation: str = "lbfgs"     # "lbfgs" (L-BFGS: FIRE takes 1.2-2.3x its CPU on the 6k bed to rho = 0.95),
                                  # "fire" (FIRE alone) or "newton" (FIRE finishes solves Newton crawls through;
                                  # 3x slower than FIRE on 1000 spheres), studies/performance.md
    neighbours: str = "grid"      # candidate pairs from a cell "grid" or the CGAL "triangulation" (same pairs;
                                  # the grid rebuilds 10x faster for monodisperse beds, studies/performance.md)
    double_ended: bool = False
    die_curvature: bool = False
    max_iterations: int | None = None  # solver iterations per step before ConvergenceError; None: the solver's
                                       # default (FIRE and L-BFGS max(1 000 000, 25 N), Newton 1 000). Onset
                                       # steps take up to ~7e5 iterations on the 6k bed (studies/performance.md)
    fields: tuple = tuple(_compacta.RECORDER_FIELDS)  # every field the recorder knows
    record_every: int = 1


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
    """The static solver a setting names; both stop at the same criterion (pkg/relax/Convergence.hpp)."""
    budget = {} if settings.max_iterations is None else {"max_iterations": settings.max_iterations}
    if settings.relaxation == "newton":
        return NewtonRelaxation(tol=settings.tol, linear_solver=settings.linear_solver, label="relax", **budget)
    if settings.relaxation == "fire":
        return FireRelaxation(tol=settings.tol, label="relax", **budget)
    if settings.relaxation == "lbfgs":
        return LbfgsRelaxation(tol=settings.tol, label="relax", **budget)
    if settings.relaxation == "gradient_flow":
        return GradientFlowRelaxation(tol=settings.tol, label="relax", **budget)
    raise ValueError(f"relaxation must be 'fire', 'lbfgs', 'newton' or 'gradient_flow', got {settings.relaxation!r}")


def punch_engine(settings: CompactionSettings):
    """The punch a setting names: its increment, jamming schedule, direction and density target."""
    return PunchController(strain_increment=settings.strain_increment, until=density(settings.rho_max),
                           double_ended=settings.double_ended, jamming_increment=settings.jamming_increment,
                           jamming_span=settings.jamming_span, jamming_ramp=settings.jamming_ramp,
                           jamming_restart=settings.jamming_restart,
                           jamming_from=settings.jamming_from, unjammed_fraction=settings.unjammed_fraction,
                           label="punch")


def collider_engine(settings: CompactionSettings):
    """The candidate-pair search a setting names; both give every pair within the skin."""
    if settings.neighbours not in ("grid", "triangulation"):
        raise ValueError(f"neighbours must be 'grid' or 'triangulation', got {settings.neighbours!r}")
    return NeighbourCollider(search=settings.neighbours, label="collider")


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
        attrs = {"strain_increment": settings.strain_increment, "jamming_increment": settings.jamming_increment,
                 "jamming_span": settings.jamming_span, "jamming_from": settings.jamming_from,
                 "jamming_ramp": settings.jamming_ramp, "jamming_restart": int(settings.jamming_restart),
                 "unjammed_fraction": settings.unjammed_fraction,
                 "rho_max": settings.rho_max, "tolerance": settings.tol,
                 "relaxation": settings.relaxation, "neighbours": settings.neighbours,
                 "linear_solver": settings.linear_solver, "double_ended": settings.double_ended,
                 "radius": bed.radius, "die_diameter": bed.die_diameter, "bed_method": bed.method,
                 "initial_density": bed.relative_density()}  # compacta.resume replays the schedule from it
        if settings.max_iterations is not None:
            attrs["max_iterations"] = settings.max_iterations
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
