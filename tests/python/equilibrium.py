"""An equilibrium check for tests that does not trust the solver's own report."""
from __future__ import annotations

import numpy as np


def net_force_residual(scene, radius):
    """|r|_inf / f_mean from the scene's contact lists, f_mean over contacts with gamma/(2R) > 1e-9 (the
    solvers' force threshold); None when no contact carries force."""
    pairs, walls = scene.pair_contacts(), scene.wall_contacts()
    net = np.zeros((scene.n_particles, 3))
    np.add.at(net, pairs["i"], -pairs["force"][:, None] * pairs["normal"])
    np.add.at(net, pairs["j"], pairs["force"][:, None] * pairs["normal"])
    np.add.at(net, walls["particle"], walls["force"][:, None] * walls["normal"])
    threshold = 2e-9 * radius
    loaded = np.concatenate([pairs["force"][pairs["overlap"] > threshold], walls["force"][walls["overlap"] > threshold]])
    return np.linalg.norm(net, axis=1).max() / loaded.mean() if loaded.size else None
