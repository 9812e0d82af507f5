"""What every export format carries: per-particle fields and per-record values, computed once per state.

Particle ids are the particle's index in the recording (0-based, as pair contacts' i and j refer to them),
written as `id` in every format; a LAMMPS dump numbers atoms from 1 (its ids must be positive), so there
id = index + 1.
"""
from __future__ import annotations

import numpy as np

# name -> (unit, description): the per-particle fields in the order every format writes them.
PARTICLE_FIELDS = {
    "id": ("1", "particle index in the recording, from 0"),
    "radius": ("m", "particle radius"),
    "contacts": ("1", "non-zero contacts, pairs and walls (SPEC section 5's eps_tol)"),
    "overlap_sum": ("m", "sum of the contacts' overlap gamma"),
    "force_sum": ("N", "sum of the contact force magnitudes"),
    "net_force": ("N", "magnitude of the vector sum of the contact forces (the equilibrium residual)"),
    "wall_contacts": ("1", "non-zero contacts with walls"),
    "wall_force": ("N", "sum of the force magnitudes of its wall contacts"),
    "bulk": ("1", "1 if the centre is at least 4 R from every wall (compacta.stats.coordination)"),
    "rattler": ("1", "1 if removed by the iterative rattler rule (fewer than 4 non-zero contacts)"),
    "q6": ("1", "Steinhardt q6 over geometric neighbours (NaN without neighbours)"),
    "local_density": ("1", "sphere volume inside its Laguerre cell over the cell's volume (NaN: hidden sphere)"),
    "cell_volume": ("m^3", "volume of the particle's Laguerre cell (compacta.stats.laguerre)"),
}

# name -> unit: the per-record values.
FRAME_VALUES = {"step": "1", "record": "1", "rho": "1", "punch_travel": "m", "sigma_upper": "Pa",
                "sigma_lower": "Pa", "die_pressure": "Pa"}


def particle_fields(state, order: bool = True, cells: bool = True) -> dict:
    """name -> array of length N, in PARTICLE_FIELDS order (q6 only when order is true, the Laguerre-cell
    fields only when cells is true)."""
    n = state.n
    p = state.particles
    w = state.wall_table
    particle = w["particle"].astype(np.int64)
    nonzero = state.nonzero_walls
    fields = {
        "id": np.arange(n, dtype=np.int64),
        "radius": state.radii,
        "contacts": p.contacts.astype(np.int64),
        "overlap_sum": p.overlap_sum,
        "force_sum": p.force_sum,
        "net_force": p.net_force_magnitude,
        "wall_contacts": np.bincount(particle[nonzero], minlength=n).astype(np.int64),
        "wall_force": np.bincount(particle, np.abs(w["force"]), minlength=n),
        "bulk": state.bulk.astype(np.int64),
        "rattler": state.rattlers.astype(np.int64),
    }
    if order:
        fields["q6"] = state.q6
    if cells:
        fields["local_density"] = p.local_density
        fields["cell_volume"] = p.cell_volume
    return fields


def punch_travel(rec) -> np.ndarray:
    """Per record, how far the punches have closed the gap since the start [m]: gap_0 - gap_k. The density
    is the solid volume over the die volume between the punches, so gap_0 = gap_k rho_k / rho_0 with the
    recorded initial density; a recording without /parameters@initial_density measures from record 0."""
    gap = rec.observable("upper_punch_z") - rec.observable("lower_punch_z")
    if len(gap) == 0:
        return gap
    rho0 = rec.parameters.get("initial_density")
    if isinstance(rho0, (int, float)) and rho0 > 0 and "density" in rec.observables:
        start = gap[0] * rec.observables["density"][0] / rho0
    else:
        start = gap[0]
    return start - gap


def frame_values(state, travel: float) -> dict:
    """The per-record values of FRAME_VALUES for a state and its punch travel."""
    return {"step": state.step, "record": state.record if state.record is not None else -1, "rho": state.rho,
            "punch_travel": float(travel), "sigma_upper": state.sigma_upper, "sigma_lower": state.sigma_lower,
            "die_pressure": state.die_pressure}


def box(state) -> np.ndarray:
    """[[xlo, xhi], [ylo, yhi], [zlo, zhi]]: the die's bounding box between the punches (without a die, the
    particles' extent)."""
    r = state.die_radius if state.die_radius > 0 else float(np.max(np.abs(state.positions[:, :2])) +
                                                            state.radii.max()) if state.n else 0.0
    return np.array([[-r, r], [-r, r], [state.lower_z, state.upper_z]], float)
