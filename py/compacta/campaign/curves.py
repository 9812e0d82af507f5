"""The per-run curves, the seed-to-seed spread and the per-state table that `compacta campaign report` carries
beside the fits.

- `run_curve`: a done run's loading branch as the analysis has it (ρ, the fitted pressure, Z̄ with and without
  rattlers and whether the state is loaded, per record) with its ρ_c and the bed's initial density, and the
  bulk crystalline fraction and the zones' densities (Laguerre cells) of each analysed state. The report's
  curve figures (curve_figures.py) draw these.
- `seed_spread`: for every bed and m with runs of two or more seeds, the mean, the standard deviation and the
  standard error of the mean over the seeds of each headline statistic. A difference between exponents or
  between beds is judged against this spread, since one compaction path is one sample of a chaotic process;
- `spread_table`, `states_table`: the spread, and each run's first and last analysed state (tail exponents,
  fabric, crystalline fraction), as the Markdown tables of summary.md.
"""
from __future__ import annotations

import statistics

SPREAD_KEYS = ("onset", "rho_c", "Z_c", "theta", "beta", "K_over_kappa", "crystalline_final", "Z_network_onset",
               "rho_bulk_onset", "rho_wall_onset")


def run_curve(row: dict, analysis: dict) -> dict:
    steps = analysis.get("steps", {})
    peak = analysis.get("branch", {}).get("peak_record")
    pressure_key = analysis.get("pressure", {}).get("sigma", "sigma_upper")
    keep = [k for k, record in enumerate(steps.get("record", [])) if peak is None or record <= peak]
    pick = lambda name: [steps[name][k] for k in keep] if name in steps else []  # noqa: E731
    rho_c = (analysis.get("jamming", {}).get("rho_c") or {}).get("value")
    structure = [{"rho": s["rho"], "crystalline_fraction_bulk": s.get("crystalline_fraction_bulk")}
                 for s in analysis.get("structure", {}).get("states", [])]
    zones = [{"rho": s["rho"], **s["zones"]} for s in analysis.get("laguerre", {}).get("states", []) if "zones" in s]
    return {"name": row["name"], "m": row["m"], "seed": row["seed"], "rho_c": rho_c,
            "initial_density": analysis.get("compaction_equations", {}).get("initial_density"),
            "pressure": pressure_key, "rho": pick("rho"), "sigma": pick(pressure_key), "Z": pick("Z"),
            "Z_non_rattlers": pick("Z_non_rattlers"), "loaded": pick("loaded"), "structure": structure,
            "zones": zones}


def headline(row: dict, curve: dict | None) -> dict:
    """The headline statistics of one done run, from its summary row and its curve: those of SPREAD_KEYS and K
    (None where the run has no value)."""
    value = lambda entry: entry.get("value") if isinstance(entry, dict) else None  # noqa: E731
    onset = row.get("onset") or {}
    out = {"onset": onset.get("last_unjammed_rho")}
    out.update({key: value(row.get(key)) for key in ("rho_c", "Z_c", "theta", "beta", "K", "K_over_kappa")})
    states = (curve or {}).get("structure") or []
    out["crystalline_final"] = states[-1]["crystalline_fraction_bulk"] if states else None
    out["Z_network_onset"] = (row.get("network_at_onset") or {}).get("Z")
    # The zones at the first loaded state (the top of the onset bracket), when the analysis has its cells.
    first_loaded = onset.get("first_loaded_rho")
    at_onset = [z for z in (curve or {}).get("zones") or [] if first_loaded is not None and z["rho"] == first_loaded]
    out["rho_bulk_onset"] = at_onset[0]["bulk_density"] if at_onset else None
    out["rho_wall_onset"] = at_onset[0]["wall_density"] if at_onset else None
    return out


def seed_spread(rows: list, curves: dict) -> list:
    """One entry per (bed, m) with two or more done seeds: bed, m, seeds and, per statistic of SPREAD_KEYS,
    {mean, std, sem, n} over the seeds that have it (crystalline_final: at the last analysed state;
    Z_network_onset: the bulk Z of the force network at the first loaded state, analysis.py; rho_bulk_onset,
    rho_wall_onset: the zones' densities of the Laguerre cells at the first loaded state, laguerre.zones)."""
    groups = {}
    for row in rows:
        if row["state"] == "done":
            groups.setdefault((row["bed"], row["m"]), []).append(row)
    out = []
    for (bed, m), members in sorted(groups.items(), key=lambda item: (item[0][0], item[0][1])):
        if len(members) < 2:
            continue
        by_name = {c["name"]: c for c in curves.get(bed, [])}
        headlines = [headline(r, by_name.get(r["name"])) for r in members]
        entry = {"bed": bed, "m": m, "seeds": sorted(r["seed"] for r in members)}
        for key in SPREAD_KEYS:
            values = [h[key] for h in headlines if h[key] is not None]
            entry[key] = moments(values)
        out.append(entry)
    return out


def moments(values: list):
    """mean, std (n - 1), sem and n of the values; None for none, std and sem None for one."""
    if not values:
        return None
    n = len(values)
    std = statistics.stdev(values) if n > 1 else None
    return {"mean": statistics.fmean(values), "std": std, "sem": None if std is None else std / n ** 0.5, "n": n}


def spread_table(spread: list) -> list:
    """The spread as Markdown lines: mean ± standard error of the mean (n seeds)."""
    if not spread:
        return []
    lines = ["Seed-to-seed spread: mean ± standard error of the mean over the seeds (standard deviation in "
             "brackets).", "",
             "| bed | m | seeds | onset (last unjammed ρ) | ρ_c | Z̄_c | θ | β | K/κ | bulk crystalline fraction, "
             "last analysed state | Z̄ of the force network, first loaded state | ρ of the bulk, first loaded "
             "state | ρ of the wall zone, first loaded state |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for entry in spread:
        cells = []
        for key in SPREAD_KEYS:
            stats = entry.get(key)
            if not stats or stats["std"] is None:
                cells.append("–")
            else:
                cells.append(f"{stats['mean']:.4g} ± {stats['sem']:.2g} ({stats['std']:.2g})")
        lines.append(f"| {entry['bed']} | {entry['m']:g} | {', '.join(map(str, entry['seeds']))} | "
                     + " | ".join(cells) + " |")
    return lines + [""]


STATE_COLUMNS = (("forces_pp", "alpha", "α forces pp"), ("forces_pw", "alpha", "α forces pw"),
                 ("radii_pp", "alpha", "α radii pp"), ("radii_pw", "alpha", "α radii pw"),
                 ("fabric_all", "a20", "a20 all"), ("fabric_strong", "a20", "a20 strong"))


def states_table(summary: dict) -> list:
    """Per done run, at its first analysed state (the one nearest the onset) and its last: the tail exponents α
    of the force and contact-radius distributions (particle-particle and particle-wall), the fabric's a20 of
    all and of strong contacts, and the bulk crystalline fraction, as Markdown lines (values; their 95 %
    intervals are in summary.json)."""
    crystalline = {c["name"]: c["structure"] for bed in summary.get("curves", {}).values() for c in bed}
    lines = []
    for bed, runs in summary.get("states", {}).items():
        for run in sorted(runs, key=lambda r: (r["m"], r["seed"])):
            if not run["states"]:
                continue
            first, last = run["states"][0], run["states"][-1]
            cells = [_value((state.get(key) or {}).get(param)) for state in (first, last)
                     for key, param, _ in STATE_COLUMNS]
            order = crystalline.get(run["name"]) or []
            ends = [order[0], order[-1]] if order else [{}, {}]
            cells += [_number(e.get("crystalline_fraction_bulk")) for e in ends]
            lines.append(f"| {bed} | {run['m']:g} | {run['seed']} | {first['rho']:.4f} | {last['rho']:.4f} | "
                         + " | ".join(cells) + " |")
    if not lines:
        return []
    header = " | ".join(f"{title} ({where})" for where in ("first", "last") for _, _, title in STATE_COLUMNS)
    return ["Per analysed state: first = the state nearest the onset, last = the densest (values; 95 % "
            "intervals in summary.json).", "",
            f"| bed | m | seed | ρ first | ρ last | {header} | crystalline bulk (first) | crystalline bulk (last) |",
            "|---|---|---|---|---|" + "---|" * (2 * len(STATE_COLUMNS) + 2)] + lines + [""]


def _value(entry) -> str:
    return _number(entry.get("value") if isinstance(entry, dict) else None)


def _number(value) -> str:
    return "–" if value is None else f"{value:.3g}"
