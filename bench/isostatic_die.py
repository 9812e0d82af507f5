"""Is the die's force network isostatic at its jamming point, as frictionless jamming predicts?

For frictionless spheres a network that carries load needs at least as many contact forces as equations of
force balance. Once rattlers are removed (fewer than 4 contacts, again and again) the N_nr particles left
have 3 N_nr equations; the punches and the die wall are imposed, so each wall contact is one more unknown.
At the jamming point the count is isostatic: N_c = N_pp + N_pw = 3 N_nr (+1), the ratio N_c / (3 N_nr) -> 1;
in the bulk that is Z = 6. Above the onset the excess grows like (rho - rho_c)^(1/2).

The statistics count a contact as non-zero when gamma / 2R > eps_tol = 5e-5 (SPEC 5). Just above the onset
most overlaps are of that order, so that threshold drops force-carrying contacts. This script counts the
contacts of the first loaded records of each done run of a campaign again at several thresholds (the solver
itself counts a contact as force-carrying above 1e-9, LbfgsRelaxation's force_threshold) and prints, per
threshold, the ratio N_c / (3 N_nr), the bulk Z without rattlers and the rattlers' share of the bed.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/isostatic_die.py study/ --records 3 \\
        --eps 5e-5 1e-6 1e-9
    PYTHONPATH=build/python:py /usr/bin/python3 bench/isostatic_die.py hertz6k_s*.json   # beside their .h5
"""
from __future__ import annotations

import argparse

import numpy as np

import compacta
from compacta.stats import coordination as coord
from done_runs import runs

GAP_IN_RADII = 4.0   # SPEC 5: bulk


def count(rec, k: int, eps: float) -> dict:
    """N_c / (3 N_nr), bulk Z without rattlers and the rattlers' share of record k at threshold eps."""
    radii, obs = np.asarray(rec.radii, float), rec.observables
    c = coord.coordination(rec.positions(k), radii, rec.pair_contacts(k), rec.wall_contacts(k),
                           float(rec.parameters["die_radius"]), float(obs["lower_punch_z"][k]),
                           float(obs["upper_punch_z"][k]), eps, GAP_IN_RADII * float(radii.mean()))
    return {"ratio": c.isostatic_ratio, "z": c.z_non_rattlers, "rattlers": c.n_rattlers / radii.size}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sources", nargs="+", help="campaign directories or analysis JSON files")
    ap.add_argument("--records", type=int, default=3, help="loaded records from the first one on (default 3)")
    ap.add_argument("--eps", type=float, nargs="+", default=[5e-5, 1e-6, 1e-9])
    args = ap.parse_args()
    rows = []
    print("| run | record | ρ − ρ_1 | " + " | ".join(f"N_c/3N_nr, Z_nr, rattlers at {e:g}" for e in args.eps) + " |")
    print("|---|---|---|" + "---|" * len(args.eps))
    for name, analysis, path in runs(args.sources):
        rho_1 = analysis["jamming"]["onset"]["first_loaded_rho"]
        steps = analysis["steps"]
        first = [r for r, rho in zip(steps["record"], steps["rho"]) if rho >= rho_1 - 1e-12][:args.records]
        with compacta.open(path) as rec:
            for n, k in enumerate(first):
                cells = [count(rec, k, e) for e in args.eps]
                rho = float(rec.observables["density"][k])
                rows.append({"name": name, "rank": n, "drho": rho - rho_1, "cells": cells})
                print(f"| {name.rsplit('-', 1)[0]} | {k} | {rho - rho_1:.1e} | "
                      + " | ".join(f"{c['ratio']:.3f}, {c['z']:.2f}, {c['rattlers']:.2f}" for c in cells) + " |",
                      flush=True)
    print()
    print("Per rank of the loaded record (0: the first, at rho_1, the upper end of the onset bracket), over the "
          "runs: mean ± SD, [min, max]; a collapsed network (every particle a rattler) is left out and counted.")
    print()
    print("| rank | mean ρ − ρ_1 | threshold | runs with a network | N_c / 3N_nr | bulk Z_nr | rattlers |")
    print("|---|---|---|---|---|---|---|")
    for rank in range(args.records):
        at = [r for r in rows if r["rank"] == rank]
        if not at:
            continue
        for e_index, e in enumerate(args.eps):
            cells = [r["cells"][e_index] for r in at]
            standing = [c for c in cells if np.isfinite(c["ratio"])]

            def stat(key):
                v = np.array([c[key] for c in standing if np.isfinite(c[key])])
                return f"{v.mean():.3f} ± {v.std(ddof=1):.3f} [{v.min():.3f}, {v.max():.3f}]" if v.size > 1 else "–"
            print(f"| {rank} | {np.mean([r['drho'] for r in at]):.1e} | {e:g} | {len(standing)} of {len(cells)} | "
                  f"{stat('ratio')} | {stat('z')} | {stat('rattlers')} |")


if __name__ == "__main__":
    main()
