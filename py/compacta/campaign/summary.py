"""`compacta campaign report DIR`: the campaign's summary JSON and figures from its runs' analyses.

summary.json (format "compacta-campaign-summary", version 1)::

  campaign, counts {done, failed, running, pending}
  runs     one row per planned run, in plan order: name, bed, m, seed, state; for a done run rho_c, Z_c, Z_0,
           theta (jamming fit), K, beta, K_over_kappa (pressure fit), each {value, ci95} or null, onset
           {last_unjammed_rho, first_loaded_rho, width} (the analysis's bracket of the jamming point),
           network_at_onset {eps, record, rho, Z, isostatic_ratio} (the force network of the first loaded
           state, counted at the solvers' force threshold; null in analyses made before it), heckel
           {P_y, D_A, D_B, r_squared}, kawakita {a, P_K, r_squared} and cooper_eaton {a_1, k_1, a_2, k_2,
           r_squared} (the compaction equations; null without them, {error} when the fit failed), final_rho,
           steps, and timing {seconds, compaction_seconds, analysis_seconds (wall), compaction_cpu_seconds,
           analysis_cpu_seconds (null when the worker did not record them), host, resumed_at_step (a
           compaction resumed from a killed one's records: its times cover the steps after it)}; for a failed run
           error {type, message, stage, step, density}; for a run not done, progress {records, rho, source} when
           it has records (overview.py) and note, the reason it is left (notes.py), when it has one
  warnings  present when the notes could not be read (notes.py): the reason
  fits     per bed: beta and K, K_over_kappa across m (fits.py)
  states   per bed, per done run: the force and radius distribution parameters and the fabric coefficients
           of each analysed state (rho, pp/pw fits, all/strong a20, a40, a60)
  structure  per done run whose analysis has a "structure" entry: that entry (absent otherwise)
  laguerre   per done run whose analysis has Laguerre cells: bed, m, seed and per analysed state
             (compacta.stats.laguerre.headline) record, rho, solid_fraction, the bulk and near-wall mean local
             density, violating_fraction (particles whose V_sphere > V_cell: the local law's displaced material
             no longer fits), the fitted k and its KS distance, and the median pore hole radius / R (absent
             otherwise)
  curves   per bed, per done run: its loading branch (rho, the fitted pressure sigma, Z, Z_non_rattlers,
           loaded per record), rho_c, the initial density, and the bulk crystalline fraction and the zones'
           densities (Laguerre cells) of each analysed state (curves.py)
  spread   per bed and m with two or more done seeds: mean, std, sem and n over the seeds of the onset, rho_c,
           Z_c, theta, beta, K_over_kappa, the last analysed state's bulk crystalline fraction, and the force
           network's bulk Z and the bulk's and the wall zone's density at the first loaded state
  sizes    when two beds have done runs at one m: the beds side by side (sizes.py): beds {bed, D_over_2R},
           pooled_seed_std, by_m [{m, beds {bed: {statistic: {mean, n}}}, pairs [{from, to, statistic:
           {delta, z}}]}] and overall [{from, to, m_count, statistic: {mean_z, min_z, max_z, n}}] (absent
           otherwise)
"""
from __future__ import annotations

from ..stats import laguerre
from . import fits, sizes
from .curves import run_curve, seed_spread, spread_table, states_table
from .notes import RunNotes
from .overview import describe_left, left, run_seconds
from ..atomic import write_atomic
from .store import CampaignDirectory, write_json

SUMMARY_FORMAT = "compacta-campaign-summary"
SUMMARY_VERSION = 1
JAMMING_KEYS = ("rho_c", "Z_c", "Z_0", "theta")
PRESSURE_KEYS = ("K", "beta", "K_over_kappa")
EQUATION_KEYS = {"heckel": ("P_y", "D_A", "D_B"), "kawakita": ("a", "P_K"),
                 "cooper_eaton": ("a_1", "k_1", "a_2", "k_2")}


def summarize(directory: CampaignDirectory) -> dict:
    plan = directory.plan()
    notes, warnings = RunNotes(directory).read()
    rows, states, structure, cells, curves = [], {}, {}, {}, {}
    counts = {"done": 0, "failed": 0, "running": 0, "pending": 0}
    for run, state in directory.states():
        spec = run["spec"]
        row = {"name": run["name"], "bed": spec["bed"]["name"], "m": spec["law"]["m"], "seed": spec["bed"]["seed"],
               "state": state}
        counts[state] += 1
        if state == "done":
            analysis = directory.load_analysis(run["name"], run["hash"])
            row.update(fitted_row(analysis))
            states.setdefault(row["bed"], []).append(_states(row, analysis))
            curves.setdefault(row["bed"], []).append(run_curve(row, analysis))
            if "structure" in analysis:
                structure[run["name"]] = {"bed": row["bed"], "m": row["m"], "seed": row["seed"],
                                          "structure": analysis["structure"]}
            if analysis.get("laguerre", {}).get("states"):
                cells[run["name"]] = {"bed": row["bed"], "m": row["m"], "seed": row["seed"],
                                      "states": [laguerre.headline(s) for s in analysis["laguerre"]["states"]]}
        else:
            row.update(left(directory, run, state, notes))
            if state == "failed":
                error = directory.load_error(run["name"], run["hash"]) or {}
                row["error"] = {k: error.get(k) for k in ("type", "message", "stage", "step", "density")}
        rows.append(row)
    by_bed = {}
    for row in rows:
        if row["state"] == "done":
            by_bed.setdefault(row["bed"], []).append(row)
    fitted = {bed: {"beta": fits.fit_beta(bed_rows), "K": fits.fit_k(bed_rows, "K"),
                    "K_over_kappa": fits.fit_k(bed_rows, "K_over_kappa")} for bed, bed_rows in by_bed.items()}
    summary = {"format": SUMMARY_FORMAT, "format_version": SUMMARY_VERSION, "campaign": plan.get("name"),
               "counts": counts, "runs": rows, "fits": fitted, "states": states, "curves": curves,
               "spread": seed_spread(rows, curves)}
    beds = {run["spec"]["bed"]["name"]: run["spec"]["bed"] for run in plan["runs"]}
    bed_sizes = {name: bed["die_diameter"] / (2.0 * bed["radius"]) for name, bed in beds.items()}
    comparison = sizes.compare(summary, bed_sizes)
    if comparison:
        summary["sizes"] = comparison
    if warnings:
        summary["warnings"] = warnings
    if structure:
        summary["structure"] = structure
    if cells:
        summary["laguerre"] = cells
    return summary


def fitted_row(analysis: dict) -> dict:
    """The fitted part of a run's summary row, from its analysis (the `runs` entries of the module docstring)."""
    jam, pr = analysis.get("jamming", {}), analysis.get("pressure", {})
    out = {key: _estimate(jam.get(key)) for key in JAMMING_KEYS}
    out["onset"] = jam.get("onset")  # the densities that bracket the jamming point (compacta/analysis.py)
    out["network_at_onset"] = jam.get("network_at_onset")   # its force network, counted at the solvers' threshold
    out.update({key: _estimate(pr.get(key)) for key in PRESSURE_KEYS})
    out.update(_equations(analysis.get("compaction_equations", {})))
    fit_errors = {name: part["error"] for name, part in (("jamming", jam), ("pressure", pr)) if "error" in part}
    if fit_errors:
        out["fit_errors"] = fit_errors
    campaign = analysis.get("campaign", {})
    compaction = campaign.get("compaction", {})
    out["final_rho"] = compaction.get("final", {}).get("density")
    out["steps"] = compaction.get("steps")
    out["timing"] = {"seconds": run_seconds(campaign), "compaction_seconds": compaction.get("seconds"),
                     "compaction_cpu_seconds": compaction.get("cpu_seconds"),
                     "analysis_seconds": campaign.get("analysis_seconds"),
                     "analysis_cpu_seconds": campaign.get("analysis_cpu_seconds"), "host": campaign.get("host"),
                     "resumed_at_step": compaction.get("resumed_at_step")}  # > 0: times cover the later steps
    return out


def _equations(equations: dict) -> dict:
    """The Heckel, Kawakita and Cooper-Eaton parameters of a run, with R^2 of each fit (null: the analysis has no
    such fit; an analysis of before Cooper-Eaton has none of it)."""
    out = {}
    for name, keys in EQUATION_KEYS.items():
        fit = equations.get(name)
        if not isinstance(fit, dict):
            out[name] = None
        elif "error" in fit:
            out[name] = {"error": fit["error"]}
        else:
            out[name] = {key: _estimate(fit.get(key)) for key in keys}
            out[name]["r_squared"] = fit.get("fit", {}).get("r_squared")
    return out


def _estimate(entry):
    if not isinstance(entry, dict) or "value" not in entry:
        return None
    return {"value": entry["value"], "ci95": entry.get("ci95")}


def _parameter(fit: dict, name: str):
    """A distribution parameter, fitted or derived."""
    if not isinstance(fit, dict) or "error" in fit:
        return None
    entry = fit.get(name, fit.get("derived", {}).get(name))
    return _estimate(entry)


def _states(row: dict, analysis: dict) -> dict:
    out = {"name": row["name"], "m": row["m"], "seed": row["seed"], "states": []}
    forces = analysis.get("forces", {}).get("states", [])
    radii = analysis.get("radii", {}).get("states", [])
    fabric = analysis.get("fabric", {}).get("states", [])
    for force_state, radius_state, fabric_state in zip(forces, radii, fabric):
        entry = {"record": force_state["record"], "rho": force_state["rho"]}
        for contact in ("pp", "pw"):
            entry[f"forces_{contact}"] = {p: _parameter(force_state.get(contact), p)
                                          for p in ("alpha", "gamma", "lambda", "f_0")}
            entry[f"radii_{contact}"] = {p: _parameter(radius_state.get(contact), p)
                                         for p in ("alpha", "gamma", "lambda", "a_0")}
        for group in ("all", "strong"):
            projection = fabric_state.get(group, {}).get("count", {}).get("projection", {})
            entry[f"fabric_{group}"] = {c: _estimate(projection.get(c)) for c in ("a20", "a40", "a60")}
        out["states"].append(entry)
    return out


def _cell(entry, digits=4) -> str:
    if not entry or entry.get("value") is None:
        return "–"
    low, high = entry.get("ci95") or (None, None)
    show = lambda v: "?" if v is None else f"{v:.{digits}g}"  # noqa: E731
    return f"{show(entry['value'])} [{show(low)}, {show(high)}]"


def _bracket(onset) -> str:
    """The onset's bracket as 'low–high': a width near a nominal increment's ~0.01 means the path jumped over
    the jamming point, and theta is not resolved (doc/campaign.md)."""
    if not onset or onset.get("width") is None:
        return "–"
    return f"{onset['last_unjammed_rho']:.4f}–{onset['first_loaded_rho']:.4f}"


def _network(network) -> str:
    """The force network at the onset as 'Z, N_c/3N_nr' (isostatic: 6, 1)."""
    if not network or network.get("Z") is None:
        return "–"
    ratio = network.get("isostatic_ratio")
    return f"{network['Z']:.3f}, {'–' if ratio is None else f'{ratio:.3f}'}"


def markdown_table(summary: dict) -> str:
    """The runs as a Markdown table (value [95 % interval]), then the fits across m."""
    lines = [line for text in summary.get("warnings", []) for line in (f"Warning: {text}", "")]
    lines += ["| bed | m | seed | state | ρ_c | Z̄_c | θ | β | K/κ | onset bracket | force network at the onset: "
              "Z̄, N_c/3N_nr | final ρ | steps | compaction wall [s] | analysis wall [s] | compaction CPU [s] | "
              "analysis CPU [s] |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in summary["runs"]:
        timing = row.get("timing", {})
        seconds = [timing.get(k) for k in ("compaction_seconds", "analysis_seconds", "compaction_cpu_seconds",
                                           "analysis_cpu_seconds")]
        state = row["state"] if row["state"] != "failed" else f"failed: {row['error'].get('type')}"
        state = "; ".join(part for part in (state, describe_left(row)) if part)
        final = row.get("final_rho")
        lines.append(f"| {row['bed']} | {row['m']:g} | {row['seed']} | {state} | "
                     + " | ".join(_cell(row.get(k)) for k in ("rho_c", "Z_c", "theta", "beta", "K_over_kappa"))
                     + f" | {_bracket(row.get('onset'))} | {_network(row.get('network_at_onset'))}"
                     + f" | {'–' if final is None else f'{final:.4f}'} | {row.get('steps', '–') or '–'} | "
                     + " | ".join("–" if v is None else f"{v:.1f}" for v in seconds) + " |")
    lines.append("")
    lines.extend(spread_table(summary.get("spread", [])))
    lines.extend(sizes.size_table(summary.get("sizes")))
    lines.extend(states_table(summary))
    lines.extend(_equation_table(summary["runs"]))
    for bed, fitted in summary["fits"].items():
        for name, parts in (("beta", ("beta_inf", "beta_1")), ("K_over_kappa", ("K_over_kappa_1", "K_over_kappa_inf"))):
            fit = fitted[name]
            if "error" in fit:
                lines.append(f"- {bed}, {name}(m): {fit['error']}")
            else:
                values = ", ".join(f"{p} = {_cell(fit[p])}" for p in parts)
                lines.append(f"- {bed}, {fit['model']}: {values} ({fit['n_points']} runs, residual std "
                             f"{fit['residual_std']:.3g} in units of the runs' standard errors)")
    return "\n".join(lines) + "\n"


def _equation_table(rows) -> list:
    """The compaction equations of the done runs, one row each: Heckel's P_y, D_A, D_B, Kawakita's a, P_K and
    Cooper-Eaton's a_1, k_1, a_2, k_2 ("not fitted" where the analysis has none of an equation)."""
    done = [row for row in rows if row["state"] == "done" and any(row.get(name) for name in EQUATION_KEYS)]
    if not done:
        return []
    lines = ["| bed | m | seed | Heckel P_y [Pa] | D_A | D_B | R² | Kawakita a | P_K [Pa] | R² | "
             "Cooper–Eaton a_1 | k_1 [Pa] | a_2 | k_2 [Pa] | R² |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in done:
        cells = []
        for name, keys in EQUATION_KEYS.items():
            fit = row.get(name) or {"error": "not fitted"}
            if "error" in fit:
                text = fit["error"] if len(fit["error"]) <= 60 else fit["error"][:57] + "..."   # all in summary.json
                cells += [f"error: {text}"] + ["–"] * len(keys)
            else:
                r2 = fit.get("r_squared")
                cells += [_cell(fit.get(k)) for k in keys] + ["–" if r2 is None else f"{r2:.4f}"]
        lines.append(f"| {row['bed']} | {row['m']:g} | {row['seed']} | " + " | ".join(cells) + " |")
    return lines + [""]


def write(directory, bed: str | None = None) -> dict:
    """Write DIR/summary.json, DIR/summary.md (the table) and `DIR/figures/*.png`; returns their paths."""
    from . import figures  # heavy: matplotlib
    directory = directory if isinstance(directory, CampaignDirectory) else CampaignDirectory(directory)
    summary = summarize(directory)
    path = directory.root / "summary.json"
    write_json(path, summary)
    write_atomic(directory.root / "summary.md", markdown_table(summary))
    directory.figures_dir.mkdir(exist_ok=True)
    written = figures.write_all(summary, directory.figures_dir, bed=bed)
    return {"summary": path, "table": directory.root / "summary.md", "figures": written}
