"""The campaign's figures (matplotlib, PNG), from the summary dict of report.py.

- vs_m.png: rho_c, Z_c, theta, beta, K/kappa against m with 95 % intervals, one marker per bed, and the fits
  of beta(m) and K(m) across m drawn on their panels (the study's five-panel figure);
- distributions_BED.png: the force and radius distribution parameters (particle-particle contacts) against
  rho at several m, for one bed (the first with done runs, or the one asked for);
- fabric_BED.png: the fabric coefficients a20, a40 of all and of strong contacts against rho, coloured by m;
- structure.png: the scalar structure statistics of the analyses against m, when the analyses carry them;
- equations_vs_m.png: the Heckel (P_y, D_B) and Kawakita (a, P_K) parameters against m;
- local_law.png: the fraction of particles whose displaced material no longer fits their Laguerre cell, and
  the bulk local density, against rho, one curve per run (coloured by m), when the analyses carry the cells;
- curves_BED.png, compaction_equations_BED.png, crystalline_BED.png, distributions_vs_m_BED.png: the curves
  along the loading branch and the parameters against m at the onset and at the end (curve_figures.py);
- sizes.png: the beds side by side against 2R/D, when two beds share an m (size_figures.py).
"""
from __future__ import annotations

import math

import numpy as np
from pathlib import Path

from . import curve_figures, fits, size_figures
from .plotting import colour_by_m, errorbar, pyplot

MARKERS = {"6k": "o", "20k": "s", "40k": "^"}
OTHER_MARKERS = "DvP*Xh"
MAX_CURVES = 6


def _marker(bed: str, beds: list) -> str:
    if bed in MARKERS:
        return MARKERS[bed]
    others = [b for b in beds if b not in MARKERS]
    return OTHER_MARKERS[others.index(bed) % len(OTHER_MARKERS)]


def _done_by_bed(summary):
    out = {}
    for row in summary["runs"]:
        if row["state"] == "done":
            out.setdefault(row["bed"], []).append(row)
    for rows in out.values():
        rows.sort(key=lambda r: r["m"])
    return out


def vs_m(summary, path):
    plt = pyplot()
    panels = [("rho_c", r"$\rho_c$", 1.0), ("Z_c", r"$\bar Z_c$", 1.0), ("theta", r"$\theta$", 1.0),
              ("beta", r"$\beta$", 1.0), ("K_over_kappa", r"$K/\kappa$", 1.0)]
    fig, axes = plt.subplots(1, 5, figsize=(19, 3.8))
    by_bed = _done_by_bed(summary)
    beds = list(by_bed)
    colors = {bed: f"C{k}" for k, bed in enumerate(beds)}
    for ax, (key, label, scale) in zip(axes, panels):
        for bed, rows in by_bed.items():
            errorbar(ax, [r["m"] for r in rows], [r.get(key) for r in rows], scale, fmt=_marker(bed, beds),
                      color=colors[bed], label=bed, markersize=5)
            fit = summary["fits"].get(bed, {}).get("beta" if key == "beta" else key)
            if key in ("beta", "K_over_kappa") and fit and "error" not in fit:
                grid = np.linspace(min(r["m"] for r in rows), max(r["m"] for r in rows), 200)
                curve = fits.beta_curve(fit, grid) if key == "beta" else fits.k_curve(fit, grid, "K_over_kappa")
                ax.plot(grid, curve, "-", color=colors[bed], lw=1, label=f"{bed} fit")
        ax.set_xlabel("m")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    failed = [r for r in summary["runs"] if r["state"] == "failed"]
    title = f"campaign {summary.get('campaign')}: {summary['counts']['done']} runs done"
    if failed:
        failed_m = ", ".join(f"{r['m']:g}" for r in failed)
        title += f", {len(failed)} failed (m = {failed_m})"
    fig.suptitle(title + "; bars: 95 % intervals; lines: fits across m")
    if beds:
        axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _spread(entries: list, count: int = MAX_CURVES) -> list:
    """Up to `count` of the entries (sorted by m), evenly spread in m."""
    entries = sorted(entries, key=lambda e: e["m"])
    if len(entries) <= count:
        return entries
    picks = np.unique(np.round(np.linspace(0, len(entries) - 1, count)).astype(int))
    return [entries[k] for k in picks]


def _curves_vs_rho(summary, bed, groups, path, title):
    """groups: [(row title, state key, parameters)]; one column per parameter, one line per m."""
    plt = pyplot()
    runs = _spread(summary["states"].get(bed, []))
    columns = max(len(params) for _, _, params in groups)
    fig, axes = plt.subplots(len(groups), columns, figsize=(3.6 * columns, 3.0 * len(groups)), squeeze=False)
    colour = colour_by_m(plt, [r["m"] for r in runs])
    for row_axes, (row_title, key, params) in zip(axes, groups):
        for ax, param in zip(row_axes, params):
            for run in runs:
                color = colour(run["m"])
                rhos = [s["rho"] for s in run["states"]]
                entries = [s.get(key, {}).get(param) for s in run["states"]]
                errorbar(ax, rhos, entries, fmt="o-", color=color, markersize=3, lw=0.8, label=f"m = {run['m']:g}")
            ax.set_title(f"{row_title}: {param}", fontsize=9)
            ax.set_xlabel(r"$\rho$")
            ax.grid(alpha=0.3)
        for ax in row_axes[len(params):]:
            ax.axis("off")
    if runs:
        axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{title}, bed {bed} (95 % intervals)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def structure_vs_m(summary, path) -> bool:
    """Scalar structure statistics (numbers or {value, ci95} up to two levels deep) against m."""
    entries = summary.get("structure", {})
    series = {}
    for item in entries.values():
        for name, value in _scalars(item["structure"]):
            series.setdefault(name, []).append((item["bed"], item["m"], value))
    if not series:
        return False
    plt = pyplot()
    names = sorted(series)[:12]
    columns = min(4, len(names))
    rows = math.ceil(len(names) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.8 * columns, 3.0 * rows), squeeze=False)
    beds = sorted({b for s in series.values() for b, _, _ in s})
    for ax, name in zip(axes.flat, names):
        for k, bed in enumerate(beds):
            points = sorted(((m, v) for b, m, v in series[name] if b == bed), key=lambda p: p[0])  # seeds tie in m
            errorbar(ax, [m for m, _ in points], [v for _, v in points], fmt=_marker(bed, beds), color=f"C{k}",
                      label=bed, markersize=4)
        ax.set_title(name, fontsize=8)
        ax.set_xlabel("m")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle("structure statistics of the analysed recordings")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def local_law_vs_rho(summary, path) -> bool:
    """Violating fraction and bulk local density against rho for every run with Laguerre cells."""
    runs = summary.get("laguerre", {})
    if not runs:
        return False
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    ms = sorted({r["m"] for r in runs.values()})
    cmap = plt.get_cmap("viridis")
    for name, run in sorted(runs.items(), key=lambda item: (item[1]["m"], item[0])):
        good = [s for s in run["states"] if "error" not in s]
        rho = [s["rho"] for s in good]
        colour = cmap(ms.index(run["m"]) / max(1, len(ms) - 1))
        label = f"{run['bed']} m = {run['m']:g} seed {run['seed']}"
        axes[0].plot(rho, [s["violating_fraction"] for s in good], "o-", ms=3, color=colour, label=label)
        axes[1].plot(rho, [s["local_density_bulk"] for s in good], "o-", ms=3, color=colour, label=label)
    axes[0].set_ylabel("fraction with V_sphere > V_cell")
    axes[1].set_ylabel("bulk local density")
    for ax in axes:
        ax.set_xlabel(r"$\rho$")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6)
    fig.suptitle("where the local contact law stops conserving volume (Laguerre cells)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def _scalars(value, prefix="", depth=0):
    """(dotted name, {value, ci95}) of the numeric leaves of a structure entry; lists are skipped except a
    list of per-state dicts, of which the last (densest analysed) state is taken."""
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        yield prefix, {"value": float(value), "ci95": None}
        return
    if isinstance(value, dict):
        if "value" in value and isinstance(value["value"], (int, float)):
            yield prefix, {"value": float(value["value"]), "ci95": value.get("ci95")}
            return
        if depth < 3:
            for k, v in value.items():
                yield from _scalars(v, f"{prefix}.{k}" if prefix else str(k), depth + 1)
        return
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value) and depth < 3:
        yield from _scalars(value[-1], f"{prefix}[last]", depth + 1)


# (equation, parameter, axis label, scale): the compaction equations' panels of equations_vs_m.png
EQUATION_PANELS = [("heckel", "P_y", "Heckel yield pressure $P_y$ (MPa)", 1e-6),
                   ("heckel", "D_B", "Heckel $D_B = D_A - D_0$", 1.0),
                   ("kawakita", "a", "Kawakita $a$", 1.0),
                   ("kawakita", "P_K", "Kawakita $P_K = 1/b$ (MPa)", 1e-6)]


def _equation_parameter(row, equation, name):
    fit = row.get(equation)
    return None if not isinstance(fit, dict) or "error" in fit else fit.get(name)


def equations_vs_m(summary, path) -> bool:
    """The figure, when some done run has a compaction-equation fit; False (nothing written) otherwise."""
    by_bed = _done_by_bed(summary)
    if not any(_equation_parameter(r, equation, name) for rows in by_bed.values() for r in rows
               for equation, name, _, _ in EQUATION_PANELS):
        return False
    plt = pyplot()
    fig, axes = plt.subplots(1, len(EQUATION_PANELS), figsize=(4.2 * len(EQUATION_PANELS), 3.8))
    beds = list(by_bed)
    for ax, (equation, name, label, scale) in zip(axes, EQUATION_PANELS):
        for k, (bed, rows) in enumerate(by_bed.items()):
            errorbar(ax, [r["m"] for r in rows], [_equation_parameter(r, equation, name) for r in rows], scale,
                      fmt=_marker(bed, beds), color=f"C{k}", label=bed, markersize=5)
        ax.set_xlabel("m")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"campaign {summary.get('campaign')}: compaction equations of the done runs; bars: 95 % intervals")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def write_all(summary, folder, bed: str | None = None) -> list:
    folder = Path(folder)
    paths = []
    target = folder / "vs_m.png"
    vs_m(summary, target)
    paths.append(target)
    beds = [bed] if bed else list(summary["states"])[:1]
    for b in beds:
        if b not in summary["states"]:
            raise ValueError(f"bed {b!r} has no done runs; beds with runs: {', '.join(summary['states']) or 'none'}")
        target = folder / f"distributions_{b}.png"
        _curves_vs_rho(summary, b, [("forces pp", "forces_pp", ("alpha", "gamma", "lambda", "f_0")),
                                    ("radii pp", "radii_pp", ("alpha", "gamma", "lambda", "a_0"))],
                       target, "force and contact-radius distributions")
        paths.append(target)
        target = folder / f"fabric_{b}.png"
        _curves_vs_rho(summary, b, [("all contacts", "fabric_all", ("a20", "a40", "a60")),
                                    ("strong contacts", "fabric_strong", ("a20", "a40", "a60"))],
                       target, "fabric (count-weighted projection)")
        paths.append(target)
        paths.extend(curve_figures.write_for_bed(summary, folder, b))
    target = folder / "structure.png"
    if structure_vs_m(summary, target):
        paths.append(target)
    target = folder / "local_law.png"
    if local_law_vs_rho(summary, target):
        paths.append(target)
    target = folder / "equations_vs_m.png"
    if equations_vs_m(summary, target):
        paths.append(target)
    target = folder / "sizes.png"
    if size_figures.sizes_vs_wall_share(summary, target):
        paths.append(target)
    return paths
