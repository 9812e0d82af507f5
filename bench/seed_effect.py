"""How much of the seed-to-seed spread belongs to the deposited bed, and how much to the compaction path?

A campaign's runs of one seed start from the same deposited bed at every m. With several seeds at several m
(the study's 6k bed: seeds 1-4 at m = 1, 3, 10), each statistic x[seed, m] is decomposed as a two-way layout
without replication: x = mean + seed effect + m effect + residual. The seed effect is what the bed sets for
every m alike; the residual is what differs between the paths of one bed at different m. The F test of the
seed effect (3 and 6 degrees of freedom for 4 seeds x 3 m) says whether the bed's share is resolved, and
the variance components give that share of a single run's seed-to-seed variance,
(MS_seed - MS_residual)/n_m over that plus MS_residual (0 when MS_seed < MS_residual). K/kappa is taken in
logarithm (its spread grows with its value).

    PYTHONPATH=build/python:py /usr/bin/python3 bench/seed_effect.py study/summary.json --bed 6k --m 1 3 10
"""
from __future__ import annotations

import argparse
import json
import math

import numpy as np
from scipy import stats

from compacta.campaign.curves import SPREAD_KEYS, headline


def table(summary: dict, bed: str, exponents: list) -> tuple:
    """x[seed, m] of every statistic of SPREAD_KEYS, over the seeds that have a done run at every m."""
    curves = {c["name"]: c for c in summary.get("curves", {}).get(bed, [])}
    values = {}
    for row in summary["runs"]:
        if row["bed"] == bed and row["state"] == "done" and row["m"] in exponents:
            values[row["seed"], row["m"]] = headline(row, curves.get(row["name"]))
    seeds = sorted({seed for seed, _ in values if all((seed, m) in values for m in exponents)})
    return seeds, {key: np.array([[values[s, m][key] for m in exponents] for s in seeds], float)
                   for key in SPREAD_KEYS}


def decompose(x: np.ndarray) -> dict:
    """F, p and the seed's share of the variance of one run, for x[seed, m] (two-way, no replication)."""
    n_seeds, n_m = x.shape
    grand = x.mean()
    seed_effect = x.mean(axis=1, keepdims=True) - grand
    residual = x - grand - seed_effect - (x.mean(axis=0, keepdims=True) - grand)
    ms_seed = n_m * float(np.sum(seed_effect ** 2)) / (n_seeds - 1)
    ms_residual = float(np.sum(residual ** 2)) / ((n_seeds - 1) * (n_m - 1))
    if ms_residual > 0:
        f = ms_seed / ms_residual
    else:
        f = math.inf if ms_seed > 0 else math.nan     # every run equal: nothing to split
    seed_variance = max((ms_seed - ms_residual) / n_m, 0.0)
    return {"F": f, "p": float(stats.f.sf(f, n_seeds - 1, (n_seeds - 1) * (n_m - 1))) if not math.isnan(f) else None,
            "share": seed_variance / (seed_variance + ms_residual) if seed_variance + ms_residual > 0 else None,
            "seed_std": math.sqrt(seed_variance), "path_std": math.sqrt(ms_residual)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("summary", help="a campaign's summary.json")
    ap.add_argument("--bed", required=True)
    ap.add_argument("--m", type=float, nargs="+", required=True, help="the exponents with several seeds")
    args = ap.parse_args()
    with open(args.summary) as f:
        summary = json.load(f)
    seeds, x = table(summary, args.bed, args.m)
    if len(seeds) < 2 or len(args.m) < 2:
        raise SystemExit(f"need two or more seeds done at every m of {args.m} on bed {args.bed}; have {seeds}")
    print(f"bed {args.bed}, seeds {seeds}, m {[f'{m:g}' for m in args.m]}")
    print("| statistic | F | p | bed's share of a run's seed-to-seed variance | bed SD | path SD |")
    print("|---|---|---|---|---|---|")
    for key, values in x.items():
        if np.isnan(values).any():
            print(f"| {key} | – | – | – | – | – |")
            continue
        logged = key == "K_over_kappa"
        result = decompose(np.log(values) if logged else values)
        name = "ln K/κ" if logged else key
        show = lambda v, spec: "–" if v is None or math.isnan(v) else format(v, spec)  # noqa: E731
        print(f"| {name} | {show(result['F'], '.3g')} | {show(result['p'], '.3f')} | {show(result['share'], '.2f')} | "
              f"{result['seed_std']:.3g} | {result['path_std']:.3g} |")


if __name__ == "__main__":
    main()
