"""An equilibrium check for tests that does not trust the solver's own report."""
from __future__ import annotations

import numpy as np


def net_force_residual(scene, radius):
    """|r|_inf / f_mean from the scene's contact lists, f_mean over contacts with gamma/(2R) above the solvers'
    force threshold 1e-9; None for an unjammed state: no overlap above that threshold or the step's contact
    resolution (what the punch set from its increment), whichever is larger."""
    pairs, walls = scene.pair_contacts(), scene.wall_contacts()
    net = np.zeros((scene.n_particles, 3))
    np.add.at(net, pairs["i"], -pairs["force"][:, None] * pairs["normal"])
    np.add.at(net, pairs["j"], pairs["force"][:, None] * pairs["normal"])
    np.add.at(net, walls["particle"], walls["force"][:, None] * walls["normal"])
    threshold = 2e-9 * radius
    unjammed = 2.0 * radius * max(1e-9, scene.contact_resolution)
    if not (np.any(pairs["overlap"] > unjammed) or np.any(walls["overlap"] > unjammed)):
        return None
    loaded = np.concatenate([pairs["force"][pairs["overlap"] > threshold], walls["force"][walls["overlap"] > threshold]])
    return np.linalg.norm(net, axis=1).max() / loaded.mean() if loaded.size else None
