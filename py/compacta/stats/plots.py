"""PNG figures of an analysis (matplotlib, Agg backend: no display needed).

write_all(result, directory) writes::

  coordination.png               Z(rho), with and without rattlers, and the jamming fit
  pressure.png                   punch and die-wall pressures against rho - rho_c (log-log), pressure fit
  compaction_equations.png       the Heckel and Kawakita plots with their fitted lines (equation_plots.py)
  distributions_record<k>.png    force and contact-radius PDFs against histograms, one per chosen state
  fabric_record<k>.png           polar plots of the normal density with the fitted expansions
  parameters_vs_density.png      distribution and fabric parameters (with 95 % intervals) against rho
  structure.png                  crystalline fraction (bulk, near-wall), layered-bond fraction and layering
                                 contrast against rho; qbar6 histograms and g(r) of a few states
  layering.png                   number-density profiles from the lower punch, the upper punch and the die
                                 wall for a few states
  laguerre.png                   local density (bulk, near wall), reduced cell volume and its k-Gamma fit,
                                 pores, axial and radial density profiles, the local law's violating fraction
                                 (laguerre_plots.py)

and returns the list of paths.
"""
from __future__ import annotations

import os

from .figure_support import figure_states, save as _save  # first: it sets matplotlib's Agg backend
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import fabric, jamming, reliability  # noqa: E402
from .equation_plots import plot_compaction_equations  # noqa: E402
from .laguerre_plots import plot_laguerre  # noqa: E402
from . import structure


def write_all(result, directory, max_state_figures: int = 4) -> list:
    """All figures; the per-state ones for at most max_state_figures of the analysed states (first,
    last and evenly between), since each costs about a second to draw."""
    os.makedirs(directory, exist_ok=True)
    paths = [plot_coordination(result, os.path.join(directory, "coordination.png")),
             plot_pressure(result, os.path.join(directory, "pressure.png")),
             plot_compaction_equations(result, os.path.join(directory, "compaction_equations.png"))]
    for state in figure_states(result.states, max_state_figures):
        paths.append(plot_distributions(state, os.path.join(directory, f"distributions_record{state.record}.png")))
        paths.append(plot_fabric(state, os.path.join(directory, f"fabric_record{state.record}.png")))
    if result.states:
        paths.append(plot_parameters(result, os.path.join(directory, "parameters_vs_density.png")))
    if any(s.structure for s in result.states):
        paths.append(plot_structure(result, os.path.join(directory, "structure.png"), max_state_figures))
        paths.append(plot_layering(result, os.path.join(directory, "layering.png"), max_state_figures))
    paths.append(plot_laguerre(result, os.path.join(directory, "laguerre.png"), max_state_figures))
    return [p for p in paths if p]


def _ci_text(est, digits=3):
    """value [low, high]; "(b)" marks an end at a model constraint, "–" an end the data do not bound, and a
    parameter the data do not determine is written "not identifiable"."""
    fmt = f"{{:.{digits}g}}"
    if not getattr(est, "identifiable", True):
        return f"{fmt.format(est.value)} (not identifiable)"
    low, high = est.ci95
    marks = getattr(est, "at_bound", (False, False))
    ends = ", ".join(("–" if v is None else fmt.format(v)) + (" (b)" if b else "")
                     for v, b in zip((low, high), marks))
    return f"{fmt.format(est.value)} [{ends}]"


def plot_coordination(result, path):
    c = result.curves
    fig, ax = plt.subplots(figsize=(7, 5))
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.11, top=0.93)
    loaded = c["loaded"]
    if loaded.any():
        ax.plot(c["rho"][loaded], c["Z"][loaded], "o", ms=4, label="Z̄, bulk particles")
        ax.plot(c["rho"][loaded], c["Z_non_rattlers"][loaded], "s", ms=4, mfc="none",
                label="Z̄, bulk without rattlers")
    if (~loaded).any():
        ax.plot(c["rho"][~loaded], c["Z"][~loaded], "x", color="grey", label="unloaded states")
    fit = result.jamming_fit
    if fit is not None:
        rho_c = fit["rho_c"]
        grid = np.linspace(rho_c.value, c["rho"][loaded].max(), 300)
        label = (f"fit: ρ_c = {_ci_text(rho_c, 4)}\n     Z̄_c = {_ci_text(fit['Z_c'])}, "
                 f"Z̄_0 = {_ci_text(fit['Z_0'])}\n     θ = {_ci_text(fit['theta'])}")
        ax.plot(grid, jamming.jamming_curve(fit, grid), "-", color="C3", label=label)
        low, high = rho_c.ci95
        if low is not None and high is not None:
            ax.axvspan(low, high, color="C3", alpha=0.12, label="ρ_c 95 % interval")
    ax.set_xlabel("relative density ρ (–)")
    ax.set_ylabel("mean coordination number Z̄ (contacts per particle)")
    ax.set_title("Coordination number and jamming fit  Z̄ − Z̄_c = Z̄_0 (ρ − ρ_c)^θ", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_pressure(result, path):
    c = result.curves
    fit = result.pressure_fit
    rho_c = result.pressure_rho_c
    fig, ax = plt.subplots(figsize=(7, 5))
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.11, top=0.93)
    if rho_c is None:
        # no fit: still show the measured pressures, against rho
        for key, label, marker in (("sigma_upper", "σ_up, upper punch", "o"),
                                   ("sigma_lower", "σ_low, lower punch", "s"), ("die_pressure", "die-wall pressure", "^")):
            keep = c[key] > 0
            if keep.any():
                ax.semilogy(c["rho"][keep], c[key][keep] / 1e6, marker, ms=3, mfc="none", label=label)
        ax.set_title("Pressures (no pressure fit: " + result.json["pressure"].get("error", "?")[:60] + "…)",
                     fontsize=9)
        ax.set_xlabel("relative density ρ (–)")
        ax.set_ylabel("pressure (MPa)")
        if ax.lines:
            ax.legend(fontsize=8)
        ax.grid(alpha=0.3, which="both")
        return _save(fig, path)
    x = c["rho"] - rho_c
    x_fit = fit.rho - rho_c
    # states much closer to rho_c than the fitted ones (one may sit on rho_c itself) would stretch the
    # log axis over decades of nothing: they are left out of the figure, and counted in the legend
    shown = c["loaded"] & (x >= x_fit.min() / 2)
    hidden = int(np.sum(c["loaded"] & ~shown))
    for key, label, marker in (("sigma_upper", "σ_up, upper punch", "o"), ("sigma_lower", "σ_low, lower punch", "s"),
                               ("die_pressure", "die-wall pressure", "^")):
        keep = shown & (c[key] > 0)
        ax.loglog(x[keep], c[key][keep] / 1e6, marker, ms=4, mfc="none" if marker != "o" else None, label=label)
    if hidden:
        ax.plot([], [], " ", label=f"({hidden} loaded state(s) at ρ − ρ_c < {x_fit.min() / 2:.2g} not shown)")
    grid = np.geomspace(x_fit.min(), x_fit.max(), 200)
    ax.loglog(grid, jamming.pressure_curve(fit, rho_c + grid, rho_c) / 1e6, "-", color="C3",
              label=f"fit to {result.json['pressure']['sigma']}: K = {_ci_text(fit['K'])} Pa\n"
                    f"     β = {_ci_text(fit['beta'])}")
    ax.set_xlabel(f"ρ − ρ_c (–),  ρ_c = {rho_c:.4f}")
    ax.set_ylabel("pressure (MPa)")
    ax.set_title("Pressure fit  σ = K (ρ − ρ_c)^β", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3, which="both")
    return _save(fig, path)


def _histogram_panel(ax, samples, fit, xlabel, title, log_y):
    if samples is None or len(samples) == 0:
        ax.text(0.5, 0.5, "no non-zero contacts", ha="center", transform=ax.transAxes)
    else:
        top = np.quantile(samples, 0.999)
        edges = np.linspace(0.0, top, 41)
        ax.hist(samples, bins=edges, density=True, histtype="stepfilled", alpha=0.35, color="C0",
                label=f"histogram (n = {len(samples)})")
        if not isinstance(fit, str) and fit is not None:
            grid = np.linspace(top / 2000, top, 400)
            lost = [n for n, e in fit.parameters.items() if not e.identifiable]
            unphysical = [n for n, e in fit.parameters.items()
                          if e.identifiable and reliability.crosses_bound(n, e.to_json())]
            verdict = "describes the data" if fit.describes_data else "DOES NOT describe the data"
            ax.plot(grid, fit.pdf(grid), "-", color="C3",
                    label="ML fit: " + ", ".join(f"{n} = {e.value:.3g}" + (" (!)" if n in lost + unphysical else "")
                                                 for n, e in fit.parameters.items())
                    + f"\nKS D = {fit.ks_statistic:.3f}, p = {fit.ks_p_value:.2g}: {verdict}"
                    + (f"\n(!) not identifiable: {', '.join(lost)}" if lost else "")
                    + (f"\n(!) interval beyond its physical bound: {', '.join(unphysical)}" if unphysical else ""))
        elif isinstance(fit, str):
            ax.text(0.5, 0.6, "no fit: " + fit, ha="center", transform=ax.transAxes, fontsize=7, wrap=True)
        if log_y:
            ax.set_yscale("log")
            positive = np.histogram(samples, edges, density=True)[0]
            positive = positive[positive > 0]
            if positive.size:
                ax.set_ylim(positive.min() / 3, positive.max() * 3)
        ax.legend(fontsize=7, loc="upper right")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("probability density (–)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)


def plot_distributions(state, path):
    fig, axes = plt.subplots(2, 3, figsize=(16, 8))
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.07, top=0.92, wspace=0.2, hspace=0.3)
    for col, contact, name in ((0, "pp", "particle–particle, bulk"),
                               (1, "pp_near_wall", "particle–particle, near wall"), (2, "pw", "particle–wall")):
        _histogram_panel(axes[0, col], state.force_samples.get(contact), state.forces.get(contact),
                         "normalised contact force f / f_av (–)", f"forces, {name}", log_y=True)
        _histogram_panel(axes[1, col], state.radius_samples.get(contact), state.radii.get(contact),
                         "normalised contact radius a / a_av (–)", f"contact radii, {name}", log_y=False)
    fig.suptitle(f"Record {state.record}, ρ = {state.rho:.4f}", fontsize=11)
    return _save(fig, path)


def plot_fabric(state, path):
    fig, axes = plt.subplots(2, 2, figsize=(10, 11), subplot_kw={"projection": "polar"})
    fig.subplots_adjust(left=0.06, right=0.94, bottom=0.1, top=0.9, wspace=0.35, hspace=0.55)
    theta = np.linspace(0, 2 * np.pi, 721)
    x_line = np.abs(np.cos(theta))
    for row, subset in enumerate(("all", "strong")):
        for col, weighting in enumerate(("count", "force")):
            ax = axes[row, col]
            ax.set_theta_zero_location("N")          # die axis vertical: theta from the axis
            ax.set_theta_direction(-1)
            entry = state.fabric[subset][weighting]
            title = (f"{'all non-zero' if subset == 'all' else 'strong (f > f_av)'} contacts, "
                     f"{weighting}-weighted (n = {entry['n']})")
            ax.set_title(title, fontsize=9, pad=14)
            if "error" in entry:
                ax.text(0, 0, entry["error"], ha="center", fontsize=7)
                continue
            xs = state.axial_cosine if subset == "all" else state.axial_cosine[state.pair_forces > state.pair_forces.mean()]
            w = None
            if weighting == "force":
                w = state.pair_forces if subset == "all" else state.pair_forces[state.pair_forces > state.pair_forces.mean()]
            edges, y, _ = fabric.histogram(xs, w, bins=state.bins)
            centres = 0.5 * (edges[1:] + edges[:-1])
            polar = np.arccos(centres)               # 0..pi/2 from the axis, mirrored to the other quadrants
            angles = np.concatenate([polar, np.pi - polar, np.pi + polar, 2 * np.pi - polar])
            ax.plot(angles, np.tile(y, 4), "o", ms=3, color="k", label="histogram 4πξ")
            for order, style in zip(fabric.ORDERS, ("--", "-.", "-")):
                fit = entry["fit"][f"order{order}"]
                coefficients = [fit[n].value for n in fabric.COEFFICIENTS[:order]]
                ax.plot(theta, fabric.density(x_line, coefficients), style,
                        label=f"order {order}: χ²/dof = {fit['chi2'] / fit['dof']:.2f}")
            ax.plot(theta, np.ones_like(theta), ":", color="grey", lw=1, label="isotropic")
            ax.set_rlabel_position(135)
            ax.tick_params(labelsize=7)
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(-0.12, -0.1), ncol=2)
    fig.suptitle(f"Contact-normal density 4πξ(θ) (–), θ from the die axis; record {state.record}, "
                 f"ρ = {state.rho:.4f}", fontsize=11)
    return _save(fig, path)


def plot_parameters(result, path):
    states = result.states
    rho = np.array([s.rho for s in states])
    radius = ("alpha", "a_0", "gamma", "lambda")
    panels = [("forces, particle–particle (bulk)", [("forces", "pp", n) for n in ("alpha", "gamma")]),
              ("forces, particle–wall", [("forces", "pw", n) for n in ("alpha", "lambda")]),
              ("contact radii, particle–particle (bulk)", [("radii", "pp", n) for n in radius]),
              ("contact radii, particle–wall", [("radii", "pw", n) for n in radius]),
              ("fabric, all bulk contacts (projection, count)", [("fabric", "all", n) for n in fabric.COEFFICIENTS]),
              ("fabric, strong bulk contacts (projection, count)",
               [("fabric", "strong", n) for n in fabric.COEFFICIENTS])]
    fig, axes = plt.subplots(2, 3, figsize=(14, 8))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.08, top=0.91, wspace=0.25, hspace=0.35)
    for ax, (title, series) in zip(axes.ravel(), panels):
        for k, (what, key, name) in enumerate(series):
            values, low, high, lost = [], [], [], []
            for s in states:
                est = _state_estimate(s, what, key, name)
                values.append(np.nan if est is None else est.value)
                low.append(np.nan if est is None or est.ci95[0] is None else est.ci95[0])
                high.append(np.nan if est is None or est.ci95[1] is None else est.ci95[1])
                # a value the data do not determine, or do not hold to physical values, is not a point
                lost.append(est is not None and (not est.identifiable
                                                 or reliability.crosses_bound(name, est.to_json())))
            values, low, high, lost = map(np.asarray, (values, low, high, lost))
            if np.all(np.isnan(values)):
                continue
            x = rho + 0.0006 * (k - len(series) / 2) * np.ptp(rho)
            err = np.abs(np.vstack([values - low, high - values]))
            shown = np.where(lost, np.nan, values)
            line = ax.errorbar(x, shown, yerr=np.nan_to_num(err), fmt="o-", ms=3, capsize=2, label=_symbol(name))
            if lost.any():
                ax.plot(x[lost], np.full(lost.sum(), 0.03), "x", color=line[0].get_color(), ms=7,
                        transform=ax.get_xaxis_transform(),
                        label=f"{_symbol(name)}: not identifiable or beyond its physical bound")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("relative density ρ (–)")
        ax.set_ylabel("parameter value (–)")
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
    fig.suptitle("Distribution (bulk contacts) and fabric (bulk) parameters with 95 % intervals; "
                 "× marks states where the data do not determine the parameter", fontsize=11)
    return _save(fig, path)


def _state_estimate(state, what, key, name):
    if what == "fabric":
        entry = state.fabric[key]["count"]
        return entry["projection"][name] if "projection" in entry else None
    fit = (state.forces if what == "forces" else state.radii).get(key)
    if fit is None or isinstance(fit, str):
        return None
    return fit.parameters.get(name)


def _symbol(name):
    return {"alpha": "α", "gamma": "γ", "lambda": "λ", "a_0": "a₀", "a20": "a₂₀", "a40": "a₄₀",
            "a60": "a₆₀"}.get(name, name)


def plot_structure(result, path, max_states=4):
    states = [s for s in result.states if s.structure]
    rho = np.array([s.rho for s in states])
    st = [s.structure for s in states]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.08, top=0.9, wspace=0.27, hspace=0.38)
    ax = axes[0, 0]
    ax.plot(rho, [x["crystalline_fraction_bulk"] for x in st], "o-", label="bulk particles")
    ax.plot(rho, [x["crystalline_fraction_wall"] for x in st], "s--", mfc="none", label="near-wall particles")
    for name, marker in (("fcc", "^"), ("hcp", "v"), ("bcc", "d")):
        ax.plot(rho, [x["lattice_fraction_bulk"][name] for x in st], marker + ":", ms=4, lw=0.8,
                label=f"bulk, {name.upper()}-like (nearest in q̄₄–q̄₆)")
    stacked = [x.get("stacking_crystalline_bulk", {}) for x in st]
    ax.plot(rho, [x.get("hcp_like", np.nan) for x in stacked], "x-.", color="k", lw=0.8,
            label="of crystalline bulk with layers along the axis:\nshare stacked HCP-like (eclipsed)")
    ax.set_xlabel("relative density ρ (–)")
    ax.set_ylabel("crystalline fraction (–)")
    ax.set_title(f"Crystalline particles: ≥ {st[0]['min_solid_bonds']} solid bonds "
                 f"(d₆ > {st[0]['solid_threshold']})", fontsize=9)
    ax.set_ylim(-0.02, 1.45)                      # room for the legend above the data
    ax.legend(fontsize=6.5, loc="upper left", ncol=2)
    ax.grid(alpha=0.3)

    ax = axes[0, 1]
    ax.plot(rho, [x["layered_bond_fraction"] for x in st], "o-", label="bulk non-zero pair contacts")
    iso = next((x["layered_bonds"]["isotropic"] for x in st if "layered_bonds" in x), None)
    if iso is not None:
        ax.axhline(iso, color="grey", ls=":", label=f"isotropic fabric ({100 * iso:.1f} %)")
    ax.set_ylim(0, 1)
    _label_panel(ax, "relative density ρ (–)", "layered-bond fraction (–)",
                 "Bonds within 6° of 90° or 35.3° from the die axis")

    ax = axes[0, 2]
    for key, label, marker in (("lower_punch", "lower punch", "o"), ("upper_punch", "upper punch", "s"),
                               ("die_wall", "die wall", "^")):
        ax.plot(rho, [x["layering"][key]["contrast"] for x in st], marker + "-", ms=4, label=label)
    ax.plot(rho, [x["layering"]["die_wall"]["noise"] for x in st], ":", color="grey",
            label="counting noise of a structureless bed (die wall)")
    ax.plot(rho, [x["layering"]["lower_punch"]["noise"] for x in st], "--", color="grey", lw=0.8,
            label="counting noise (punch)")
    _label_panel(ax, "relative density ρ (–)", "RMS of n(s)/n̄ − 1 beyond the gap (–)",
                 "Layering contrast of the density profiles")

    shown = figure_states(states, max_states)
    ax = axes[1, 0]
    for s in shown:
        h = s.structure["q6bar_histogram"]
        edges = np.asarray(h["edges"])
        counts = np.asarray(h["bulk"], float)
        if counts.sum() > 0:
            ax.step(edges[:-1], counts / (counts.sum() * np.diff(edges)), where="post", label=f"ρ = {s.rho:.3f}")
    refs = _lattice_references()
    for name, (q4, q6) in refs.items():
        ax.axvline(q6, color="grey", ls=":", lw=0.8)
        ax.text(q6, ax.get_ylim()[1] * 0.95, name.upper(), fontsize=7, rotation=90, va="top", ha="right")
    _label_panel(ax, "q̄₆ (Lechner–Dellago averaged), bulk particles (–)", "probability density (–)",
                 "q̄₆ distributions (perfect-lattice values dotted)")

    ax = axes[1, 1]
    for k, s in enumerate(shown):
        g = s.structure.get("g_r")
        if g:
            ax.plot(np.asarray(g["r"]), np.asarray(g["g"], float) + 2.0 * k, "-", lw=1,
                    label=f"ρ = {s.rho:.3f} (+{2 * k})")
    for x in (1.0, np.sqrt(2.0), np.sqrt(3.0), 2.0):
        ax.axvline(x, color="grey", ls=":", lw=0.8)
    _label_panel(ax, "r / mean diameter (–)  (dotted: 1, √2, √3, 2)",
                 "g(r), bulk particles, offset by 2 per state (–)", "Radial distribution function")

    ax = axes[1, 2]
    ax.plot(rho, [x["q6_mean"] for x in st], "o-", label="⟨q₆⟩")
    ax.plot(rho, [x["q6bar_mean"] for x in st], "s-", label="⟨q̄₆⟩")
    ax.plot(rho, [x["q4bar_mean"] for x in st], "^-", label="⟨q̄₄⟩")
    _label_panel(ax, "relative density ρ (–)", "mean over bulk particles (–)",
                 f"Bond-orientational order, neighbours |r_ij| < {st[0]['cutoff']:g} (R_i + R_j)")
    fig.suptitle("Structure: crystalline particles (ten Wolde–Frenkel solid bonds), layering and g(r)", fontsize=11)
    return _save(fig, path)


def _label_panel(ax, xlabel, ylabel, title):
    """A panel of the structure figure: axis labels, title, legend and grid, in the figure's sizes."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)


def _lattice_references():
    return structure.lattice_references()


def plot_layering(result, path, max_states=4):
    states = figure_states([s for s in result.states if s.structure and "layering" in s.structure], max_states)
    fig, axes = plt.subplots(3, 1, figsize=(12, 10))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.06, top=0.93, hspace=0.4)
    for ax, (key, label) in zip(axes, (("lower_punch", "lower punch"), ("upper_punch", "upper punch"),
                                       ("die_wall", "die wall"))):
        for k, s in enumerate(states):
            prof = s.structure["layering"][key]
            ax.plot(np.asarray(prof["distance"]), np.asarray(prof["density"], float) + 4.0 * k, "-", lw=0.8,
                    label=f"ρ = {s.rho:.3f} (+{4 * k}), contrast {prof['contrast']:.2f}")
        ax.set_xlabel(f"distance of the centre from the {label} (particle radii)")
        ax.set_ylabel("n(s) / n̄, offset 4 per state (–)")
        ax.set_title(f"Number-density profile from the {label} (bins of "
                     f"{states[0].structure['layering']['bin_width'] if states else '?'} R)", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
    fig.suptitle("Layering: density of centres against the distance from each boundary", fontsize=11)
    return _save(fig, path)
