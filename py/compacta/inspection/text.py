"""The text of a State (its repr) and the lines a scene's and a recording's summaries (summary.py) share."""
from __future__ import annotations

import numpy as np


def number(x) -> str:
    return f"{x:.6g}"


def measures_line(state) -> str:
    if np.isnan(state.rho):
        return "  (no die measures)"
    return (f"  rho = {state.rho:.4f}, sigma_up = {state.sigma_upper:.4g} Pa, sigma_low = {state.sigma_lower:.4g} Pa, "
            f"die pressure = {state.die_pressure:.4g} Pa")


def contacts_line(state) -> str:
    z = state.z_bulk
    z_text = "n/a (no bulk particles)" if np.isnan(z) else f"{z:.3f} ({int(state.bulk.sum())} bulk particles)"
    return (f"  contacts: {len(state.pairs)} pair ({int(state.nonzero_pairs.sum())} non-zero), {len(state.walls)} wall "
            f"({int(state.nonzero_walls.sum())} non-zero); bulk Z = {z_text}, rattlers {state.n_rattlers}")


def state_summary(state) -> str:
    radius = f"{number(float(state.radii.mean()))} m" if state.n else "-"
    return "\n".join([f"State {state.label}: N = {state.n}, R = {radius}", measures_line(state),
                      contacts_line(state)])
