"""The beds side by side: does a statistic still change with the bed's size, or has it converged?

A die of diameter D holding spheres of radius R has a share of its spheres near the wall that falls as 2R/D,
so a statistic that still drifts between beds of growing D/2R is one the wall still sets. For every m with
done runs on two or more beds, `compare` gives each bed's value of each statistic (the mean over its seeds)
and, for each pair of beds adjacent in D/2R, the difference in units of its expected scatter,

    z = (x_larger - x_smaller) / (s * sqrt(1/n_larger + 1/n_smaller)),

with s the root mean square of that statistic's seed-to-seed standard deviations over every bed and m that has
two or more seeds, and n the seeds behind each value. The study has seeds on its smallest bed only, whose
spread is the largest of the beds (a larger bed averages over more spheres), which makes z smaller rather
than larger. But s rests on few seeds (z is a t-like ratio with their degrees of freedom), and the table
makes dozens of comparisons, so a few z beyond ±2 come by chance: a drift is one that holds across m and
grows with the step in D/2R.

Over all m, each pair of beds gets the mean z and the range of z. The mean is judged as one z, not with an
error shrunk by the number of m: the runs of one seed start from the same deposited bed at every m, and on the
study's 6k bed that shared start carries 74-81 % of the seed-to-seed variance of beta and K/kappa
(bench/seed_effect.py; studies/study.md). A bed's sample offset is common to all its m and does not average
out over them.

Statistics: the headline ones of the seed spread (curves.SPREAD_KEYS) and, at each run's first analysed state
(nearest the onset) and its last (the densest), the tail exponents of the force and contact-radius
distributions (particle-particle and particle-wall) and a20 of all and of strong contacts.
"""
from __future__ import annotations

import math
import statistics

from .curves import SPREAD_KEYS, STATE_COLUMNS, headline, moments

STATE_KEYS = tuple(f"{key}_{param}_{where}" for where in ("first", "last") for key, param, _ in STATE_COLUMNS)
TITLES = {"onset": "onset", "rho_c": "ρ_c", "Z_c": "Z̄_c", "theta": "θ", "beta": "β", "K_over_kappa": "K/κ",
          "crystalline_final": "crystalline (last)", "Z_network_onset": "Z̄ network (onset)",
          "rho_bulk_onset": "ρ bulk (onset)", "rho_wall_onset": "ρ wall zone (onset)"}
TITLES.update({f"{key}_{param}_{where}": f"{title} ({where})" for where in ("first", "last")
               for key, param, title in STATE_COLUMNS})
KEYS = SPREAD_KEYS + STATE_KEYS


def run_statistics(row: dict, curve: dict | None, states: dict | None) -> dict:
    """Every statistic of KEYS for one done run (None where it has no value)."""
    out = headline(row, curve)
    out = {key: out.get(key) for key in SPREAD_KEYS}
    analysed = (states or {}).get("states") or []
    for where, state in (("first", analysed[0] if analysed else None), ("last", analysed[-1] if analysed else None)):
        for key, param, _ in STATE_COLUMNS:
            entry = ((state or {}).get(key) or {}).get(param)
            out[f"{key}_{param}_{where}"] = entry.get("value") if isinstance(entry, dict) else None
    return out


def compare(summary: dict, bed_sizes: dict) -> dict | None:
    """The comparison of the module docstring; bed_sizes {bed: D/2R}. None unless two beds share an m."""
    curves = {c["name"]: c for runs in summary.get("curves", {}).values() for c in runs}
    states = {s["name"]: s for runs in summary.get("states", {}).values() for s in runs}
    values = {}                                              # (bed, m) -> [statistics of each seed]
    for row in summary["runs"]:
        if row["state"] == "done":
            values.setdefault((row["bed"], row["m"]), []).append(
                run_statistics(row, curves.get(row["name"]), states.get(row["name"])))
    beds_of_m = {}
    for bed, m in values:
        beds_of_m.setdefault(m, set()).add(bed)
    shared = sorted(m for m, beds in beds_of_m.items() if len(beds) > 1)
    if not shared:
        return None
    pooled = _pooled_std(values)
    order = sorted({bed for m in shared for bed in beds_of_m[m]}, key=lambda bed: bed_sizes[bed])
    by_m = []
    for m in shared:
        beds = [bed for bed in order if bed in beds_of_m[m]]
        means = {bed: {key: _mean([v[key] for v in values[bed, m]]) for key in KEYS} for bed in beds}
        pairs = []
        for smaller, larger in zip(beds, beds[1:]):
            pair = {"from": smaller, "to": larger}
            for key in KEYS:
                pair[key] = _z(means[smaller][key], means[larger][key], pooled.get(key))
            pairs.append(pair)
        by_m.append({"m": m, "beds": means, "pairs": pairs})
    return {"beds": [{"bed": bed, "D_over_2R": bed_sizes[bed]} for bed in order], "pooled_seed_std": pooled,
            "by_m": by_m, "overall": _overall(by_m)}


def _mean(items):
    stats = moments([v for v in items if v is not None])
    return None if stats is None else {"mean": stats["mean"], "n": stats["n"]}


def _pooled_std(values: dict) -> dict:
    """Root mean square over (bed, m) groups of two or more seeds of each statistic's standard deviation (the
    groups weighted alike: the study's have four seeds each)."""
    out = {}
    for key in KEYS:
        variances = []
        for members in values.values():
            present = [v[key] for v in members if v[key] is not None]
            if len(present) > 1:
                variances.append(statistics.variance(present))
        if variances:
            out[key] = math.sqrt(statistics.fmean(variances))
    return out


def _z(smaller, larger, std):
    if smaller is None or larger is None:
        return None
    delta = larger["mean"] - smaller["mean"]
    scale = None if not std else std * math.sqrt(1.0 / larger["n"] + 1.0 / smaller["n"])
    return {"delta": delta, "z": None if scale is None else delta / scale}


def _overall(by_m: list) -> list:
    """Per pair of beds: the mean, the smallest and the largest z over m, and the number of m."""
    groups = {}
    for entry in by_m:
        for pair in entry["pairs"]:
            groups.setdefault((pair["from"], pair["to"]), []).append(pair)
    out = []
    for (smaller, larger), pairs in groups.items():
        item = {"from": smaller, "to": larger, "m_count": len(pairs)}
        for key in KEYS:
            zs = [p[key]["z"] for p in pairs if p[key] is not None and p[key]["z"] is not None]
            item[key] = None if not zs else {"mean_z": statistics.fmean(zs), "min_z": min(zs), "max_z": max(zs),
                                             "n": len(zs)}
        out.append(item)
    return out


def size_table(comparison: dict | None) -> list:
    """The comparison as Markdown lines: per statistic, each bed's value at each shared m, then z."""
    if not comparison:
        return []
    beds = [b["bed"] for b in comparison["beds"]]
    sizes = ", ".join(f"{b['bed']} {b['D_over_2R']:.1f}" for b in comparison["beds"])
    lines = [f"The beds side by side (D/2R: {sizes}): each bed's value (mean over its seeds) and z of each step "
             "up in size, the difference over the pooled seed-to-seed scatter (sizes.py).", "",
             "| statistic | m | " + " | ".join(beds) + " | z (each step up) |",
             "|---|---|" + "---|" * len(beds) + "---|"]
    for key in KEYS:
        for entry in comparison["by_m"]:
            cells = [_show((entry["beds"].get(bed) or {}).get(key)) for bed in beds]
            zs = ", ".join(f"{p['from']}→{p['to']} {_z_text(p[key])}" for p in entry["pairs"])
            lines.append(f"| {TITLES[key]} | {entry['m']:g} | " + " | ".join(cells) + f" | {zs} |")
    lines += ["", "Over all shared m: mean z [smallest, largest] (number of m). The m of one seed share its "
              "deposited bed, so the mean is one z, not an average of independent ones.", "",
              "| statistic | " + " | ".join(f"{o['from']}→{o['to']}" for o in comparison["overall"]) + " |",
              "|---|" + "---|" * len(comparison["overall"])]
    for key in KEYS:
        cells = []
        for item in comparison["overall"]:
            entry = item[key]
            if entry is None:
                cells.append("–")
            else:
                cells.append(f"{entry['mean_z']:+.2g} [{entry['min_z']:+.2g}, {entry['max_z']:+.2g}] ({entry['n']})")
        lines.append(f"| {TITLES[key]} | " + " | ".join(cells) + " |")
    return lines + [""]


def _show(entry) -> str:
    if not entry:
        return "–"
    return f"{entry['mean']:.4g}" + (f" ({entry['n']} seeds)" if entry["n"] > 1 else "")


def _z_text(pair) -> str:
    if pair is None:
        return "–"
    return "–" if pair["z"] is None else f"{pair['z']:+.2g}"
