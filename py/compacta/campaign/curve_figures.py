"""The campaign's curve figures, from the summary's `curves` and `states` (curves.py), for one bed:

- curves_BED.png: Z̄(ρ) for every m, and the fitted pressure against ρ − ρ_c on log-log axes (the power law
  σ ∝ (ρ − ρ_c)^β is a straight line there);
- compaction_equations_BED.png: the Heckel plot ln(1/(1 − ρ)) and the Kawakita plot P/C against the pressure,
  C = 1 − ρ_0/ρ, over the loaded states of each run;
- crystalline_BED.png: the bulk crystalline fraction against ρ for every m, and at the last analysed state
  against m (every seed a point);
- distributions_vs_m_BED.png: the force and contact-radius distribution parameters against m at the first
  analysed state (the one nearest the onset) and at the last, with 95 % intervals.

One curve per m: the lowest seed of each m, so that an ensemble's extra seeds do not crowd the plots (they
enter the crystalline fraction's points and the summary's spread).
"""
from __future__ import annotations

import numpy as np

from ..stats.compaction_equations import fittable, heckel_ordinate, kawakita_strain
from .plotting import colour_by_m, errorbar, pyplot

DISTRIBUTION_PANELS = (("forces_pp", "alpha", "forces pp α"), ("forces_pp", "gamma", "forces pp γ"),
                       ("forces_pw", "alpha", "forces pw α"), ("radii_pp", "alpha", "radii pp α"),
                       ("radii_pp", "gamma", "radii pp γ"))


def _one_per_m(entries: list) -> list:
    """The lowest-seed entry of each m, sorted by m."""
    chosen = {}
    for entry in sorted(entries, key=lambda e: (e["m"], e["seed"])):
        chosen.setdefault(entry["m"], entry)
    return [chosen[m] for m in sorted(chosen)]


def _two_panels(summary, bed):
    """pyplot, the runs to draw (one per m), a colour for each m and a figure of two panels."""
    plt = pyplot()
    runs = _one_per_m(summary["curves"].get(bed, []))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    return plt, runs, colour_by_m(plt, [r["m"] for r in runs]), fig, axes


def _finish(plt, fig, path, title, legend_ax):
    """Grid every panel, a legend on one, the title; write and close the figure."""
    for ax in fig.axes:
        ax.grid(alpha=0.3, which="both")
    handles, _ = legend_ax.get_legend_handles_labels()
    if handles:
        legend_ax.legend(fontsize=6, ncol=2)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def curves(summary, bed, path):
    plt, runs, colour, fig, (z_ax, p_ax) = _two_panels(summary, bed)
    for run in runs:
        rho, z, sigma = (np.asarray(run[k], float) for k in ("rho", "Z", "sigma"))
        z_ax.plot(rho, z, "-", color=colour(run["m"]), lw=0.9, label=f"m = {run['m']:g}")
        if run["rho_c"] is not None:
            excess = rho - run["rho_c"]
            # rho_c is a recorded state's density: that state itself sits at round-off above it
            keep = (excess > 1e-9) & (sigma > 0) & np.asarray(run["loaded"], bool)
            p_ax.loglog(excess[keep], sigma[keep], ".-", color=colour(run["m"]), lw=0.8, markersize=2,
                        label=f"m = {run['m']:g}")
    z_ax.set(xlabel=r"$\rho$", ylabel=r"$\bar Z$ (bulk particles)")
    pressure = runs[0]["pressure"] if runs else "sigma_upper"
    p_ax.set(xlabel=r"$\rho - \rho_c$", ylabel=f"{pressure} [Pa]")
    _finish(plt, fig, path, f"bed {bed}: coordination and pressure along the loading branch", z_ax)


def compaction_equations(summary, bed, path):
    plt, runs, colour, fig, (h_ax, k_ax) = _two_panels(summary, bed)
    for run in runs:
        rho, sigma = np.asarray(run["rho"], float), np.asarray(run["sigma"], float)
        keep = np.asarray(run["loaded"], bool) & fittable(rho, sigma)
        label = f"m = {run['m']:g}"
        h_ax.plot(sigma[keep], heckel_ordinate(rho[keep]), "-", color=colour(run["m"]), lw=0.9, label=label)
        if run["initial_density"] is not None:
            strain = kawakita_strain(rho[keep], run["initial_density"])
            positive = strain > 0
            k_ax.plot(sigma[keep][positive], sigma[keep][positive] / strain[positive], "-", color=colour(run["m"]),
                      lw=0.9, label=label)
    h_ax.set(xlabel="P [Pa]", ylabel=r"Heckel: $\ln\,1/(1-\rho)$")
    k_ax.set(xlabel="P [Pa]", ylabel="Kawakita: P/C [Pa]")
    _finish(plt, fig, path, f"bed {bed}: the compaction equations' plots (loaded states)", h_ax)


def crystalline(summary, bed, path):
    plt, runs, colour, fig, (rho_ax, m_ax) = _two_panels(summary, bed)
    every = summary["curves"].get(bed, [])
    for run in runs:
        states = [s for s in run["structure"] if s["crystalline_fraction_bulk"] is not None]
        rho_ax.plot([s["rho"] for s in states], [s["crystalline_fraction_bulk"] for s in states], "o-",
                    color=colour(run["m"]), markersize=3, lw=0.9, label=f"m = {run['m']:g}")
    last = [(run["m"], run["structure"][-1]) for run in every if run["structure"]]
    m_ax.plot([m for m, _ in last], [s["crystalline_fraction_bulk"] for _, s in last], "o", markersize=4)
    rhos = sorted({round(s["rho"], 3) for _, s in last})
    rho_ax.set(xlabel=r"$\rho$", ylabel="bulk crystalline fraction")
    m_ax.set(xlabel="m", ylabel=f"bulk crystalline fraction at ρ = {', '.join(f'{r:g}' for r in rhos)}")
    _finish(plt, fig, path, f"bed {bed}: ordering (every seed a point on the right)", rho_ax)


def distributions_vs_m(summary, bed, path):
    plt = pyplot()
    runs = _one_per_m(summary["states"].get(bed, []))
    fig, axes = plt.subplots(2, len(DISTRIBUTION_PANELS), figsize=(3.4 * len(DISTRIBUTION_PANELS), 6.2),
                             squeeze=False)
    for row_axes, (pick, where) in zip(axes, ((0, "first analysed state (nearest the onset)"),
                                              (-1, "last analysed state"))):
        for ax, (key, param, title) in zip(row_axes, DISTRIBUTION_PANELS):
            chosen = [run for run in runs if run["states"]]
            entries = [run["states"][pick].get(key, {}).get(param) for run in chosen]
            errorbar(ax, [run["m"] for run in chosen], entries, fmt="o", markersize=3)
            rhos = sorted({round(run["states"][pick]["rho"], 3) for run in chosen})
            ax.set_title(f"{title}, {where}\nρ = {', '.join(f'{r:g}' for r in rhos)}", fontsize=7)
            ax.set_xlabel("m")
            ax.grid(alpha=0.3)
    fig.suptitle(f"bed {bed}: distribution parameters against m (95 % intervals)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_for_bed(summary, folder, bed) -> list:
    """The four figures of the module docstring for one bed; their paths."""
    paths = []
    for name, draw in (("curves", curves), ("compaction_equations", compaction_equations),
                       ("crystalline", crystalline), ("distributions_vs_m", distributions_vs_m)):
        target = folder / f"{name}_{bed}.png"
        draw(summary, bed, target)
        paths.append(target)
    return paths
