"""The matplotlib helpers the campaign's figure modules share (figures.py, curve_figures.py)."""
from __future__ import annotations


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def colour_by_m(plt, ms):
    """A function m -> viridis colour, linear in m over the range of `ms` (mid-scale when they are all one m)."""
    low, high = (min(ms), max(ms)) if ms else (0.0, 1.0)
    cmap = plt.get_cmap("viridis")
    return lambda m: cmap((m - low) / (high - low) if high > low else 0.5)


def errorbar(ax, xs, entries, scale=1.0, **kwargs):
    """Points with asymmetric 95 % bars; an open interval end is drawn as no bar on that side."""
    x, y, lo, hi = [], [], [], []
    for xv, e in zip(xs, entries):
        if e is None or e.get("value") is None:
            continue
        v = e["value"] * scale
        low, high = e.get("ci95") or (None, None)
        x.append(xv)
        y.append(v)
        lo.append(max(v - low * scale, 0.0) if low is not None else 0.0)
        hi.append(max(high * scale - v, 0.0) if high is not None else 0.0)
    if x:
        ax.errorbar(x, y, yerr=[lo, hi], fmt=kwargs.pop("fmt", "o"), capsize=2, **kwargs)
