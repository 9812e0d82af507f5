"""compaction_equations.png of `compacta analyze --plots`: the Heckel and Kawakita plots of the compaction curve
with their fitted lines (compaction_equations.py). Called from plots.write_all (Agg backend)."""
from __future__ import annotations

from .figure_support import save as _save  # first: it sets matplotlib's Agg backend
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .compaction_equations import fittable, heckel_ordinate, kawakita_strain  # noqa: E402


def _panel(ax, p, ordinate, fit, ylabel, title, text, y_scale=1.0):
    """The points, the ones inside the fitted window filled, and the line over the window; the ordinate is in
    the fit's units and drawn divided by y_scale."""
    ordinate = ordinate / y_scale
    if "error" in fit:
        ax.plot(p / 1e6, ordinate, "o", ms=3, mfc="none", color="C0", label="loaded states")
        ax.set_title(f"{title}: {fit['error'][:70]}", fontsize=8)
    else:
        low, high = fit["fit"]["pressure_range"]
        inside = (p >= low) & (p <= high)
        if not inside.all():
            ax.plot(p[~inside] / 1e6, ordinate[~inside], "o", ms=3, mfc="none", color="C0",
                    label="outside the window")
        ax.plot(p[inside] / 1e6, ordinate[inside], "o", ms=3, color="C0",
                label=f"fitted ({fit['fit']['points']} states)")
        grid = np.linspace(low, high, 100)
        slope, intercept = fit["fit"]["slope"]["value"], fit["fit"]["intercept"]["value"]
        r2 = fit["fit"]["r_squared"]
        ax.plot(grid / 1e6, (slope * grid + intercept) / y_scale, "-", color="C3",
                label=f"{text}\nR² = {'n/a' if r2 is None else format(r2, '.4f')}")
        ax.set_title(title, fontsize=9)
    ax.set_xlabel("punch pressure P (MPa)")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)


def _show(entry, scale=1.0, unit=""):
    low, high = entry["ci95"]
    ends = ", ".join("–" if v is None else f"{v / scale:.3g}" for v in (low, high))
    return f"{entry['value'] / scale:.3g} [{ends}]{unit}"


def plot_compaction_equations(result, path):
    equations = result.json.get("compaction_equations")
    if not equations or result.equation_points is None:
        return None
    d, p = result.equation_points
    keep = fittable(d, p)
    d, p = d[keep], p[keep]
    if d.size == 0:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.9, wspace=0.25)
    heckel, kawakita = equations["heckel"], equations["kawakita"]
    heckel_text = ("error" not in heckel and f"P_y = {_show(heckel['P_y'], 1e6, ' MPa')}, "
                   f"D_A = {_show(heckel['D_A'])}")
    _panel(axes[0], p, heckel_ordinate(d), heckel, "ln(1/(1 − D))", "Heckel  ln(1/(1 − D)) = k P + A", heckel_text)
    strain = kawakita_strain(d, equations["initial_density"])
    kawakita_text = ("error" not in kawakita and f"a = {_show(kawakita['a'])}, "
                     f"P_K = 1/b = {_show(kawakita['P_K'], 1e6, ' MPa')}")
    with np.errstate(divide="ignore", invalid="ignore"):
        ordinate = np.where(strain > 0, p / strain, np.nan)
    _panel(axes[1], p, ordinate, kawakita, "P/C (MPa),  C = 1 − D_0/D", "Kawakita  P/C = P/a + 1/(a b)",
           kawakita_text, y_scale=1e6)
    return _save(fig, path)
