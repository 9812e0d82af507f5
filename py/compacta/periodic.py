"""Triply periodic cells: a random initial state, and the coordination number without rattlers.

A scene script::

    import compacta as cp
    scene = cp.periodic.random_cell(2000, packing_fraction=0.3, ratio=1.4, seed=1, law=cp.HertzElastic(E=1, nu=0.3))
    scene.engines = [cp.IsotropicCompression(strain=1e-3, until=cp.packing_fraction(0.64)),
                     cp.NeighbourCollider(), cp.LbfgsRelaxation(tol=1e-9)]
    scene.run_until(lambda s: False)
    scene.measure()["pressure"], cp.periodic.coordination(scene)["z"]
"""
from __future__ import annotations

import numpy as np

from .compiled import require_engine
from .engines import IsotropicCompression, LbfgsRelaxation, NeighbourCollider, packing_fraction
from .scene import Scene
from .stats.coordination import RATTLER_MIN_CONTACTS, non_rattlers

_compacta = require_engine()  # this module needs the compiled engine


def cell_length(radii, packing_fraction: float) -> float:
    """Side of the cube that holds spheres of these radii at this packing fraction."""
    radii = np.asarray(radii, float)
    if not 0 < packing_fraction < 1:
        raise ValueError(f"packing_fraction must lie in (0, 1), got {packing_fraction!r}")
    return float((4.0 / 3.0 * np.pi * np.sum(radii ** 3) / packing_fraction) ** (1.0 / 3.0))


def random_cell(n: int, *, packing_fraction: float = 0.3, radius: float = 0.5, ratio: float = 1.0, seed: int = 0,
                law=None, relax: bool = True, tol: float = 1e-9):
    """n spheres at uniformly random centres in a cube at `packing_fraction`: radius `radius`, or, with
    ratio != 1, a 50:50 mixture of `radius` and ratio x `radius` (O'Hern et al., PRE 68, 011306). With relax,
    the overlaps of the random placement are relaxed by L-BFGS at tol (the scene's engines are then that
    collider and solver, and one step has run)."""
    if not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"n must be an integer >= 2, got {n!r}")
    if not (radius > 0 and ratio >= 1):
        raise ValueError("radius must be > 0 and ratio >= 1")
    radii = np.full(n, float(radius))
    if ratio != 1.0:
        radii[n // 2:] = radius * ratio
    rng = np.random.default_rng(seed)
    rng.shuffle(radii)
    side = cell_length(radii, packing_fraction)
    positions = rng.uniform(0.0, side, size=(n, 3))
    if law is None:
        law = _compacta.HertzElastic(E=1.0, nu=0.3)
    scene = Scene.periodic(positions, radii, side, law)
    if relax:
        scene.engines = [NeighbourCollider(), LbfgsRelaxation(tol=tol)]
        scene.run(1)
    return scene


def contact_pairs(scene, eps_tol: float = 0.0):
    """(i, j) of the pair contacts with gamma / (R_i + R_j) > eps_tol at the scene's current positions."""
    c = scene.pair_contacts()
    r = scene.radii
    keep = c["overlap"] / (r[c["i"]] + r[c["j"]]) > eps_tol
    return c["i"][keep], c["j"][keep]


def coordination(scene, eps_tol: float = 0.0, min_contacts: int = RATTLER_MIN_CONTACTS) -> dict:
    """Mean coordination Z over all particles and over the non-rattlers (particles left after removing, again
    and again, those with fewer than min_contacts contacts among the remaining ones; 4 = d + 1 in 3D for
    frictionless spheres), counting pair contacts with gamma / (R_i + R_j) > eps_tol."""
    n = scene.n_particles
    i, j = contact_pairs(scene, eps_tol)
    active, counts = non_rattlers(n, i, j, np.zeros(0, np.int64), min_contacts)
    kept = int(active.sum())
    return {"z_all": 2.0 * len(i) / n, "z": float(counts[active].mean()) if kept else 0.0,
            "n_rattlers": n - kept, "rattler_fraction": (n - kept) / n, "contacts": int(len(i))}


def packing_fraction_of(scene) -> float:
    """sum (4/3) pi R^3 / V of a periodic scene."""
    return float(4.0 / 3.0 * np.pi * np.sum(scene.radii ** 3) / np.prod(scene.cell))


def state_of(scene, eps_tol: float = 0.0) -> dict:
    """The measures of the current (relaxed) state: packing fraction, virial pressure, energy per particle,
    coordination with and without rattlers, and the solver's statistics."""
    m = scene.measure()
    z = coordination(scene, eps_tol)
    r = scene.relaxation
    return {"phi": m["packing_fraction"], "pressure": m["pressure"], "energy_per_particle": m["energy_per_particle"],
            "z": z["z"], "z_all": z["z_all"], "rattler_fraction": z["rattler_fraction"], "contacts": z["contacts"],
            "jammed": bool(r["jammed"]), "residual": r["residual"], "iterations": r["iterations"],
            "seconds": r["seconds"]}


class Compressor:
    """Takes a periodic scene to a packing fraction by IsotropicCompression (one affine step, then the
    relaxation), keeping its collider and solver; remembers and restores states for a bisection."""

    def __init__(self, scene, relax=None, collider=None):
        if scene.cell is None:
            raise ValueError("Compressor needs a periodic scene (Scene.periodic)")
        self.scene = scene
        self.collider = collider or NeighbourCollider()
        self.relax = relax or LbfgsRelaxation(tol=1e-9)

    def to(self, phi: float) -> dict:
        """Compress (or dilate) affinely to packing fraction phi and relax; the state reached."""
        now = packing_fraction_of(self.scene)
        strain = 0.4 if phi > now else -0.4   # the target caps the step: one scaling lands on phi
        self.scene.engines = [IsotropicCompression(strain, until=packing_fraction(phi)), self.collider, self.relax]
        self.scene.run(2)  # the second step sees the target reached and stops
        return state_of(self.scene)

    def save(self):
        return self.scene.positions, self.scene.cell

    def restore(self, saved):
        positions, cell = saved
        self.scene.cell = cell          # resets the candidate lists: the collider rebuilds
        self.scene.positions = positions


def find_jamming(compressor: Compressor, dphi: float = 1e-2, dphi_min: float = 1e-6, phi_max: float = 0.9,
                 stall_stop: float = 1e-3, stall_residual: float = 1e-8, log=None) -> dict:
    """Bisection for the jamming point along compaction (O'Hern et al., PRE 68, 011306, section II): from an
    unjammed relaxed state, compress by dphi and relax; if the relaxed state is jammed (a force-carrying
    contact after the solver's force balance, i.e. not every overlap relaxed below force_threshold), go
    back to the last unjammed state and halve dphi; stop when dphi < dphi_min. The scene is left in the last
    unjammed state. Returns phi_unjammed, phi_jammed (the closest pair), the jammed state and the history.

    A relaxation that ends with a ConvergenceError (no progress, or the iteration budget spent) at a residual
    `|r|_inf / f_mean <= stall_residual` counts as jammed: its forces balance to within a few tol, so it carries
    force-bearing contacts (an unjammed state would have met the criterion). Close to phi_J this is the
    round-off floor of the force balance (SPEC 3: about eps L / gamma) passing the solver's tol; a stall at
    dphi < stall_stop ends the bisection there ("floor" in the result), keeping the last converged jammed
    state as the closest one, since every finer step would stall too."""
    scene = compressor.scene
    history = []
    unjammed = compressor.save()
    phi_u = packing_fraction_of(scene)
    phi_j, jammed_state, floor = None, None, None
    while dphi >= dphi_min:
        if phi_u + dphi > phi_max:
            raise RuntimeError(f"no jamming below phi = {phi_max}")
        try:
            state = compressor.to(phi_u + dphi)
        except _compacta_errors() as stall:
            if not stall.residual <= stall_residual:
                raise
            state = dict(state_of(compressor.scene), jammed=True, stalled=True)
            if log:
                log(f"phi {phi_u + dphi:.7f}: stalled, counted as jammed ({stall})")
            if dphi < stall_stop:  # the closest jammed state stays the last converged one, if any
                floor = dphi
                if phi_j is None:
                    phi_j, jammed_state = state["phi"], state
                compressor.restore(unjammed)
                break
        history.append(state)
        if log:
            log(f"phi {state['phi']:.7f} jammed {state['jammed']} E/N {state['energy_per_particle']:.3e} "
                f"p {state['pressure']:.3e} iters {state['iterations']} {state['seconds']:.1f}s")
        if state["jammed"]:
            phi_j, jammed_state = state["phi"], state
            compressor.restore(unjammed)
            dphi /= 2
        else:
            unjammed = compressor.save()
            phi_u = state["phi"]
    if phi_j is None:
        raise RuntimeError("the bisection never met a jammed state")
    return {"phi_unjammed": phi_u, "phi_jammed": phi_j, "phi_j": 0.5 * (phi_u + phi_j), "jammed_state": jammed_state,
            "history": history, "floor": floor}


def _compacta_errors():
    return (_compacta.ConvergenceError,)
