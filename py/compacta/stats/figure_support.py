"""What the figure modules (plots.py, laguerre_plots.py) share: matplotlib's Agg backend (no display needed),
the resolution, the states a per-state figure draws and the save."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 120


def figure_states(states, limit):
    if len(states) <= limit:
        return list(states)
    picks = np.unique(np.round(np.linspace(0, len(states) - 1, limit)).astype(int))
    return [states[p] for p in picks]


def save(fig, path):
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
