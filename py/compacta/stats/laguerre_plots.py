"""laguerre.png of `compacta analyze --plots`: the Laguerre-cell statistics of the analysed states.

Panels: local density in the bulk and near the walls; the reduced bulk cell volume against its k-Gamma fit;
the pore (orthoradius) distribution; the axial and radial density profiles; the fraction of particles whose
displaced material no longer fits in their cell, against rho. Called from plots.write_all (Agg backend).
"""
from __future__ import annotations

from .figure_support import figure_states, save as _save  # first: it sets matplotlib's Agg backend
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats as sps  # noqa: E402


def plot_laguerre(result, path, max_states: int = 4):
    states = [s for s in result.states if s.laguerre]
    if not states:
        return None
    blocks = {b["record"]: b for b in result.json.get("laguerre", {}).get("states", []) if "error" not in b}
    shown = figure_states(states, max_states)
    fig, axes = plt.subplots(2, 3, figsize=(13.5, 7.5))
    ax = axes[0, 0]
    for c, s in enumerate(shown):
        bins = np.linspace(0.3, 1.0, 60)
        ax.hist(s.laguerre["local_density_bulk"], bins, density=True, histtype="step", color=f"C{c}",
                label=f"rho = {s.rho:.3f} bulk")
        ax.hist(s.laguerre["local_density_near_wall"], bins, density=True, histtype="step", ls=":", color=f"C{c}")
    ax.set_xlabel("local density (sphere in cell / cell)")
    ax.set_title("local density: bulk (solid), near wall (dotted)", fontsize=9)
    ax.legend(fontsize=7)

    ax = axes[0, 1]
    last = shown[-1]
    x = last.laguerre["reduced_volume"]
    if x.size:
        low, high = np.quantile(x, [0.0005, 0.9995])
        bins = np.linspace(low - 0.1 * (high - low), high + 0.1 * (high - low), 60)
        ax.hist(x, bins, density=True, histtype="step", color="k", label=f"bulk cells, rho = {last.rho:.3f}")
        fits = blocks.get(last.record, {}).get("volume_fit", {})
        grid = np.linspace(bins[0], bins[-1], 300)
        mean = float(np.mean(x)) if x.size else 1.0
        for c, name in ((3, "dodecahedron"), (2, "free_v_min")):
            fit = fits.get(name, {})
            if not fit.get("k_mle"):
                continue
            # the fit's reduced variable (V - v_min)/(<V> - v_min), drawn over V/<V>
            v_min = fit["v_min"] / fit["mean_volume"] * mean
            span = mean - v_min
            pdf = sps.gamma.pdf((grid - v_min) / span, fit["k_mle"], scale=fit["scale_mle"]) / span
            ax.plot(grid, pdf, f"C{c}", label=f"{name}: k = {fit['k_mle']:.3g} (KS D = {fit['ks_statistic']:.2g})")
    ax.set_xlabel("V / <V>")
    ax.set_title("reduced cell volume", fontsize=9)
    ax.legend(fontsize=7)

    ax = axes[0, 2]
    for c, s in enumerate(shown):
        radius = s.laguerre["pore_hole"]
        if radius.size:
            ax.hist(radius, np.linspace(0, max(0.5, float(np.quantile(radius, 0.999))), 60), density=True,
                    histtype="step", color=f"C{c}", label=f"rho = {s.rho:.3f} ({radius.size} open)")
    ax.set_xlabel("pore hole radius / mean R")
    ax.set_title("pores (open weighted Delaunay tetrahedra)", fontsize=9)
    ax.legend(fontsize=7)

    for ax, name, label in ((axes[1, 0], "axial", "(z - z_lower) / punch gap"), (axes[1, 1], "radial", "r / R_die")):
        for c, s in enumerate(shown):
            if not blocks.get(s.record, {}).get("profiles"):
                continue
            profile = blocks[s.record]["profiles"][name]
            density = np.array([np.nan if v is None else v for v in profile["density"]])
            edges = np.asarray(profile["edges"])
            where = (np.asarray(profile["centres"]) - edges[0]) / (edges[-1] - edges[0])
            ax.plot(where, density, "o-", color=f"C{c}", ms=3, label=f"rho = {s.rho:.3f}")
        ax.set_xlabel(label)
        ax.set_ylabel("sum V_in / sum V")
        ax.set_title(f"{name} density profile (cells by centroid)", fontsize=9)
        ax.legend(fontsize=7)

    ax = axes[1, 2]
    rho = [blocks[s.record]["rho"] for s in states if s.record in blocks]
    fraction = [blocks[s.record]["local_law"]["violating_fraction"] for s in states if s.record in blocks]
    ax.plot(rho, fraction, "o-", color="C3")
    ax.set_xlabel(r"$\rho$")
    ax.set_ylabel("fraction with V_sphere > V_cell")
    ax.set_title("displaced material no longer fits its cell", fontsize=9)
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle("Laguerre cells of the analysed states")
    fig.tight_layout()
    return _save(fig, path)
