"""Scene: the bodies, walls and engine list a script builds."""
from __future__ import annotations

from collections.abc import MutableSequence

import numpy as np

from .compiled import require_engine
from . import thermo as thermo_module
from .bed import Bed
from .engines import Hdf5Recorder
from . import laws, settings, validation

_compacta = require_engine()  # this module needs the compiled engine

MAX_RUN_STEPS = 2 ** 63 - 1  # Scene::run counts in a 64-bit integer


class Scene(_compacta.Scene):
    """A simulation. Build one with Scene.die(bed, law) or add spheres and walls yourself."""

    def __init__(self):
        super().__init__()
        self._engine_list = EngineList(self)
        self.law = None

    # -- construction
    @classmethod
    def die(cls, bed: Bed, law, *, die_curvature: bool = False, upper_punch_z: float | None = None) -> "Scene":
        """The study's setting: bed in a cylindrical die between a lower punch at z = 0 and an upper punch at
        the top of the bed; each sphere with its radius in bed.radii."""
        if not isinstance(bed, Bed):
            raise TypeError(f"Scene.die takes a compacta.Bed, got {type(bed).__name__}")
        if bed.n:
            validation.state(bed.positions, bed.radii, bed.die_diameter / 2, "Scene.die: the bed")
        scene = cls()
        scene.set_law(law, die_curvature=die_curvature)
        if bed.n:
            scene.add_spheres(bed.positions, bed.radii if bed.polydisperse else np.array([bed.radius]))
        rd = bed.die_diameter / 2
        top = bed.top if upper_punch_z is None else float(upper_punch_z)
        if not (top > 0 and np.isfinite(top)):
            raise ValueError(f"upper_punch_z = {upper_punch_z!r}: the upper punch must start above the lower "
                             f"punch (finite z > 0)")
        scene.add_plane("lower_punch", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        scene.add_plane("upper_punch", (0.0, 0.0, top), (0.0, 0.0, -1.0))
        scene.add_cylinder("die", (0.0, 0.0), rd)
        scene.bed = bed
        return scene

    @classmethod
    def periodic(cls, positions, radii, box, law) -> "Scene":
        """Spheres in a triply periodic cell [0, Lx) x [0, Ly) x [0, Lz), box = (Lx, Ly, Lz) [m] (or one length
        for a cube); radii of shape (N,) or one radius. No walls; centres are wrapped into the cell."""
        box = np.broadcast_to(np.asarray(box, float), (3,))
        positions = np.asarray(positions, float)
        scene = cls()
        scene.set_law(law)
        scene.cell = tuple(box)
        if positions.size:
            scene.add_spheres(positions, np.atleast_1d(np.asarray(radii, float)))
        return scene

    def add_spheres(self, centres, radii) -> None:
        """Adds spheres (centres (N, 3), radii (N,) or one radius). In a die, each centre must lie inside it and
        at least R from every other centre (validation.state), as Scene.die requires of a bed."""
        die = [w for w in self.walls if w["kind"] == "cylinder" and w["name"] == "die"]
        if die:
            x = np.asarray(centres, dtype=float)
            r = np.atleast_1d(np.asarray(radii, dtype=float))
            if x.ndim == 2 and x.shape[1:] == (3,) and r.size and np.all(np.isfinite(r)):
                validation.state(x, r, die[0]["radius"], "add_spheres")
                if self.n_particles:
                    validation.centres_apart(self.positions, float(min(r.min(), self.radii.min())),
                                             "add_spheres", others=x)
        super().add_spheres(centres, radii)

    def set_law(self, law, die_curvature: bool = False):
        laws.name_of(law)  # a TypeError names the registered laws unless it is one
        _compacta.set_contact_law(self, law, bool(die_curvature))
        self.law = law
        self.die_curvature = bool(die_curvature)

    # -- engines
    @property
    def engines(self) -> "EngineList":
        """The engine list, run in order each step; append, insert, del and item assignment reach the scene."""
        return self._engine_list

    @engines.setter
    def engines(self, engines):
        self._engine_list = EngineList(self, engines)

    def __getitem__(self, label: str):
        """The engine with this label: scene["punch"].done, scene["relax"].tol."""
        for e in self._engine_list:
            if e.label == label:
                return e
        raise KeyError(f"no engine labelled {label!r} (labels: {[e.label for e in self._engine_list if e.label]})")

    # -- running
    def _require_engines(self):
        # An empty list would count steps doing nothing (1e6 of them in run_until): a script's mistake.
        if not self._engine_list:
            raise ValueError("scene.engines is empty, so a step would do nothing: give it a punch, a collider and "
                             "a relaxation (and a recorder)")
        if self.step == 0:
            self._check_punches()
            self._check_relaxation()

    def _check_relaxation(self):
        """Before the first step: a punch moves the walls and maps the centres, but only a relaxation finds the
        equilibrium. Without one every recorded state would be an affine map of the bed with no contact forces,
        which reads like a result. (A relaxation without a collider is refused by the solver itself.) A Python
        engine may do the relaxation's job, so a list with one is not judged."""
        kinds = [type(e) for e in self._engine_list]
        if any(not k.__module__.startswith(("_compacta", "compacta.")) for k in kinds):
            return
        punch = [k for k in kinds if issubclass(k, _compacta.PunchController)]
        relax = [k for k in kinds if issubclass(k, RELAXATIONS)]
        if punch and not relax:
            raise ValueError("scene.engines has a PunchController but no relaxation engine (LbfgsRelaxation, "
                             "FireRelaxation, NewtonRelaxation, GradientFlowRelaxation): no state would be brought "
                             "to equilibrium; add a NeighbourCollider and a relaxation after the punch")

    def _check_punches(self):
        """Before the first step: every sphere centre lies between the punches (Scene.die(upper_punch_z=) below
        the bed, or positions set afterwards that stick out, would otherwise be 'done' at once or blow up).
        A compressed state may overlap a punch; only a centre beyond it is refused."""
        names = [w["name"] for w in self.walls]
        if "upper_punch" not in names or "lower_punch" not in names or not self.n_particles:
            return
        z = self.positions[:, 2]
        m = self.measure()
        upper, lower = m["upper_punch_z"], m["lower_punch_z"]
        if not z.max() < upper:
            raise ValueError(f"the upper punch (upper_punch_z = {upper:g} m) starts below sphere {int(z.argmax())}, "
                             f"whose centre is at z = {z.max():g} m: put the punch above the bed")
        if not z.min() > lower:
            raise ValueError(f"sphere {int(z.argmin())} has its centre at z = {z.min():g} m, below the lower punch "
                             f"(z = {lower:g} m)")

    def advance(self) -> bool:
        """One pass of the engine list; False when an engine stopped the run."""
        self._require_engines()
        return super().advance()

    def run(self, steps: int) -> None:
        """Run `steps` passes of the engine list (fewer if an engine stops the run)."""
        if isinstance(steps, int) and steps > MAX_RUN_STEPS:
            raise ValueError(f"run(steps): steps = {steps} is more than {MAX_RUN_STEPS} (2**63 - 1); give a smaller "
                             f"count, or run_until(predicate)")
        if isinstance(steps, int) and steps > 0:  # bad counts get the engine's own message
            self._require_engines()
        super().run(steps)

    def run_until(self, predicate, max_steps: int = 1_000_000, thermo: int = 0, stream=None) -> int:
        """Run steps until predicate(scene) holds, an engine stops the run, or max_steps have run; returns the
        steps run. thermo = k > 0 prints a line every k steps, as LAMMPS' thermo output does, to stream
        (default stdout): the step (numbered from 0, as the recording numbers it), rho and sigma_up in a die,
        the last solve's iterations and residual, and the seconds since the call (compacta.thermo)."""
        self._require_engines()
        if not thermo:
            return super().run_until(lambda _: bool(predicate(self)), max_steps)
        return thermo_module.run_until(self, predicate, max_steps, int(thermo), stream)

    # -- inspection
    def pair_contacts(self) -> dict:
        return _compacta.pair_contacts(self)

    def wall_contacts(self) -> dict:
        return _compacta.wall_contacts(self)

    def measure(self) -> dict:
        """Density, punch pressures and die reaction of the current state; in a periodic cell its packing
        fraction, virial stress and pressure, and elastic energy."""
        if self.cell is not None:
            return _compacta.measure_periodic(self)
        return _compacta.measure_die(self)

    def state(self, **options):
        """The current state as a compacta.inspection.State: .particles, .pairs, .walls, .bulk, .rattlers,
        .strong (options: eps_tol, gap_in_radii)."""
        from .inspection import state_of_scene  # heavy: compacta.inspection imports scipy
        return state_of_scene(self, **options)

    def __repr__(self):
        """A summary: N, law, walls, engines and their state, rho, sigma, contact counts."""
        from .inspection import scene_summary  # heavy: compacta.inspection imports scipy
        return scene_summary(self)

    def wall_index(self, name: str) -> int:
        for k, w in enumerate(self.walls):
            if w["name"] == name:
                return k
        raise KeyError(f"no wall named {name!r}")


RELAXATIONS = (_compacta.LbfgsRelaxation, _compacta.FireRelaxation, _compacta.NewtonRelaxation,
               _compacta.GradientFlowRelaxation)


class EngineList(MutableSequence):
    """scene.engines: a list whose every change is checked and handed to the compiled scene at once, so
    scene.engines.append(engine) runs the engine from the next step on."""

    def __init__(self, scene: Scene, engines=()):
        self._scene = scene
        self._items: list = []
        self._commit(list(engines))

    def _commit(self, engines: list):
        for e in engines:
            if not isinstance(e, _compacta.Engine):
                raise TypeError(f"scene.engines takes compacta engines, got {type(e).__name__}")
        for k, e in enumerate(engines):
            first = next(i for i, other in enumerate(engines) if other is e)
            if first != k:
                raise ValueError(f"scene.engines holds the same {type(e).__name__} twice (positions {first} and {k}): "
                                 f"it would run twice per step; an engine appears once in the list")
        labels = [e.label for e in engines if e.label]
        if len(labels) != len(set(labels)):
            raise ValueError(f"engine labels must be unique, got {labels}")
        self._items = engines  # keeps the Python objects (and their subclass state) alive
        self._scene._engines = engines
        # A recorder writes the settings its engine list carries (and the scene's bed) under /parameters, as
        # `compacta compact`'s does: the same settings, the same attributes (settings.scene_parameters).
        recorders = [e for e in engines if isinstance(e, Hdf5Recorder)]
        if recorders:
            attrs = settings.scene_parameters(self._scene, engines)
            for recorder in recorders:
                recorder.set_scene_parameters(attrs)

    def __getitem__(self, index):
        return self._items[index]

    def __setitem__(self, index, value):
        engines = list(self._items)
        engines[index] = value
        self._commit(engines)

    def __delitem__(self, index):
        engines = list(self._items)
        del engines[index]
        self._commit(engines)

    def __len__(self) -> int:
        return len(self._items)

    def insert(self, index: int, value):
        engines = list(self._items)
        engines.insert(index, value)
        self._commit(engines)

    def extend(self, values):
        self._commit(list(self._items) + list(values))

    def __iadd__(self, values):
        self.extend(values)
        return self

    def __eq__(self, other):
        return list(self) == list(other) if isinstance(other, (list, tuple, EngineList)) else NotImplemented

    def __repr__(self) -> str:
        return f"EngineList({self._items!r})"
