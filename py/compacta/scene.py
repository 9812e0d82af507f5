"""Scene: the bodies, walls and engine list a script builds."""
from __future__ import annotations

import numpy as np

import _compacta

from .bed import Bed


class Scene(_compacta.Scene):
    """A simulation. Build one with Scene.die(bed, law) or add spheres and walls yourself."""

    def __init__(self):
        super().__init__()
        self._engine_list = []
        self.law = None

    # -- construction
    @classmethod
    def die(cls, bed: Bed, law, *, die_curvature: bool = False, upper_punch_z: float | None = None) -> "Scene":
        """The study's setting: bed in a cylindrical die between a lower punch at z = 0 and an upper punch at
        the top of the bed."""
        if not isinstance(bed, Bed):
            raise TypeError(f"Scene.die takes a compacta.Bed, got {type(bed).__name__}")
        scene = cls()
        scene.set_law(law, die_curvature=die_curvature)
        if bed.n:
            scene.add_spheres(bed.positions, np.array([bed.radius]))
        rd = bed.die_diameter / 2
        top = bed.top if upper_punch_z is None else float(upper_punch_z)
        if not top > 0:
            raise ValueError("the upper punch must start above the lower punch (z > 0)")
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

    def set_law(self, law, die_curvature: bool = False):
        if not isinstance(law, (_compacta.HertzElastic, _compacta.StorakersPlastic)):
            raise TypeError("law must be compacta.HertzElastic(E=, nu=) or compacta.StorakersPlastic(kappa=, m=)")
        _compacta.set_contact_law(self, law, bool(die_curvature))
        self.law = law
        self.die_curvature = bool(die_curvature)

    # -- engines
    @property
    def engines(self):
        return list(self._engine_list)

    @engines.setter
    def engines(self, engines):
        engines = list(engines)
        for e in engines:
            if not isinstance(e, _compacta.Engine):
                raise TypeError(f"scene.engines takes compacta engines, got {type(e).__name__}")
        labels = [e.label for e in engines if e.label]
        if len(labels) != len(set(labels)):
            raise ValueError(f"engine labels must be unique, got {labels}")
        self._engine_list = engines  # keeps the Python objects (and their subclass state) alive
        self._engines = engines

    def __getitem__(self, label: str):
        for e in self._engine_list:
            if e.label == label:
                return e
        raise KeyError(f"no engine labelled {label!r} (labels: {[e.label for e in self._engine_list if e.label]})")

    # -- running
    def run_until(self, predicate, max_steps: int = 1_000_000) -> int:
        """Run steps until predicate(scene) holds, an engine stops the run, or max_steps have run."""
        return super().run_until(lambda _: bool(predicate(self)), max_steps)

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

    def wall_index(self, name: str) -> int:
        for k, w in enumerate(self.walls):
            if w["name"] == name:
                return k
        raise KeyError(f"no wall named {name!r}")
