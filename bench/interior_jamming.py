"""Where in the die does the jamming density change with the bed's size: in the interior, or near the walls?

The whole bed's density at the jamming onset (the first loaded state) is a mix of two zones: the bulk (centres
at least 4 mean radii from the die wall and both punches, SPEC 5) and the wall zone, where the walls order
the spheres into looser layers. The Laguerre cells tile the die exactly, so the bed's density is

    rho = f_b rho_b + (1 - f_b) rho_w,

f_b the bulk cells' share of the die's volume, rho_b and rho_w each zone's spheres' volume over its cells'
volume (compacta.stats.laguerre.zones, which compacta analyze reports per analysed state: a sphere counts
whole in its own cell's zone, as rho counts it whole in the die, so past the onset these are nominal
densities like rho, not solid fractions). This
script computes the three at the deposited state, at the last unjammed and the first loaded record, and at
the last record, for each done run; then it prints each bed's mean and SD over its runs, and splits the
difference of the first loaded state between the smallest bed and each larger one into its three parts
(midpoint rule: exact for this bilinear form):

    d rho = d f_b (rho_b - rho_w) + f_b d rho_b + (1 - f_b) d rho_w       (f_b, rho_b, rho_w at the midpoints)

The runs of one bed that share a seed share their deposited bed, so such runs are not independent samples.

--predict PRESET (a bed not yet run, e.g. 40k): f_b at the onset from the die's geometry, a bulk region of
the die of height H = N V_sphere / (rho_c pi D^2 / 4) whose boundary sits g radii from the walls,
f_b = (1 - 2gR/D)^2 (1 - 2gR/H), with g fitted to the smallest bed's f_b (checked against the other beds);
then rho_c = f_b rho_b + (1 - f_b) rho_w over the range of rho_b of the beds run and of rho_w from the
largest bed's to its linear trend in 2R/D.

--recording PATH (a recording without an analysis, e.g. a compaction stopped before its onset): the zones
of its deposited state and of its last three records.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/interior_jamming.py study/ [--predict 40k]
        [--recording new40k_m1.h5]
"""
from __future__ import annotations

import argparse

import numpy as np
from scipy.optimize import brentq

import compacta
from compacta.presets import PRESETS
from compacta.stats import coordination as coord
from compacta.stats import laguerre
from compacta.stats.laguerre import LaguerreCells
from done_runs import onset_records, runs

GAP_IN_RADII = 4.0   # SPEC 5: bulk
STATES = ("deposited", "last unjammed", "first loaded", "last")


def zones(rec, k: int, cells: LaguerreCells) -> dict:
    """The bed's density, the bulk cells' volume share and each zone's density at record k (laguerre.zones)."""
    radii, obs = np.asarray(rec.radii, float), rec.observables
    positions = rec.positions(k)
    die_radius = float(rec.parameters["die_radius"])
    lower, upper = float(obs["lower_punch_z"][k]), float(obs["upper_punch_z"][k])
    cells.compute(positions=positions, radii=radii, die_radius=die_radius, lower_z=lower, upper_z=upper)
    bulk = coord.bulk_mask(positions, die_radius, lower, upper, GAP_IN_RADII * float(radii.mean()))
    split = laguerre.zones(cells, bulk)
    f_b, rho_b, rho_w = split["bulk_share"], split["bulk_density"], split["wall_density"]
    rho = float(obs["density"][k])
    return {"rho": rho, "n": radii.size, "radius": float(radii.mean()), "die_diameter": 2 * die_radius,
            "f_b": f_b, "rho_b": rho_b, "rho_w": rho_w, "tiling": f_b * rho_b + (1 - f_b) * rho_w - rho}


def records(analysis, n_records: int) -> dict:
    """The records of the four states of STATES."""
    last_unjammed, first_loaded = onset_records(analysis)
    return {"deposited": 0, "last unjammed": last_unjammed, "first loaded": first_loaded, "last": n_records - 1}


def geometric_share(gap: float, n: int, die_diameter: float, radius: float, rho: float) -> float:
    """The bulk region's share of a die holding n spheres of `radius` at density rho, its boundary `gap`
    radii from the die wall and both punches."""
    height = n * 4.0 / 3.0 * np.pi * radius ** 3 / (rho * np.pi * die_diameter ** 2 / 4.0)
    return (1 - 2 * gap * radius / die_diameter) ** 2 * (1 - 2 * gap * radius / height)


def predict(means: dict, beds: list, preset: str) -> None:
    """Print f_b and rho_c of the bed `preset` from the zones of the beds run (see the module's doc)."""
    def geometry(b):
        m = means[b]
        return m["n"], m["die_diameter"], m["radius"], m["rho"]
    gap = brentq(lambda g: geometric_share(g, *geometry(beds[0])) - means[beds[0]]["f_b"], 0.5, 8.0)
    print()
    print(f"Bulk boundary fitted to the {beds[0]} bed: {gap:.3f} radii from the walls.")
    for b in beds[1:]:
        print(f"- {b}: f_b {geometric_share(gap, *geometry(b)):.4f} from the geometry, {means[b]['f_b']:.4f} measured")
    spec = PRESETS[preset]
    inverse = [2 * means[b]["radius"] / means[b]["die_diameter"] for b in beds]
    slope = np.polyfit(inverse, [means[b]["rho_w"] for b in beds], 1)[0] if len(beds) > 1 else 0.0
    target = 2 * spec["radius"] / spec["die_diameter"]
    rho_w = sorted((means[beds[-1]]["rho_w"], means[beds[-1]]["rho_w"] + slope * (target - inverse[-1])))
    rho_b = sorted((min(means[b]["rho_b"] for b in beds), max(means[b]["rho_b"] for b in beds)))
    rho_c = np.mean([means[b]["rho"] for b in beds])
    for _ in range(20):                       # f_b depends on rho_c through the height: iterate
        f_b = geometric_share(gap, spec["n"], spec["die_diameter"], spec["radius"], rho_c)
        low, high = (f_b * rb + (1 - f_b) * rw for rb, rw in zip(rho_b, rho_w))
        rho_c = 0.5 * (low + high)
    print(f"- {preset} (2R/D = {target:.4f}): f_b {f_b:.3f}; with rho_b {rho_b[0]:.4f}-{rho_b[1]:.4f} and "
          f"rho_w {rho_w[0]:.4f}-{rho_w[1]:.4f}: rho_c {low:.4f}-{high:.4f}")


def _bed(name: str) -> str:
    return name.split("-", 1)[0]


def _mean_sd(values) -> str:
    v = np.asarray(values, float)
    return f"{v.mean():.4f} ± {v.std(ddof=1):.4f}" if v.size > 1 else f"{v.mean():.4f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sources", nargs="+", help="campaign directories or analysis JSON files")
    ap.add_argument("--predict", metavar="PRESET", choices=sorted(PRESETS), help="a preset bed not yet run")
    ap.add_argument("--recording", help="also the zones of this recording's first and last three records")
    args = ap.parse_args()
    cells = LaguerreCells()
    table = {}
    print("| run | state | record | ρ | f_b | ρ_b (bulk) | ρ_w (wall zone) |")
    print("|---|---|---|---|---|---|---|")
    for name, analysis, path in runs(args.sources):
        with compacta.open(path) as rec:
            for state, k in records(analysis, len(rec)).items():
                z = zones(rec, k, cells)
                # The die wall is a polygon of 1024 sides: its area differs from the circle's by ~6e-6.
                if abs(z["tiling"]) > 2e-5:
                    raise RuntimeError(f"{name} record {k}: the cells miss the bed's density by {z['tiling']:.1e}")
                table.setdefault(_bed(name), {}).setdefault(state, []).append(z)
                print(f"| {name.rsplit('-', 1)[0]} | {state} | {k} | {z['rho']:.4f} | {z['f_b']:.4f} | "
                      f"{z['rho_b']:.4f} | {z['rho_w']:.4f} |", flush=True)
    print()
    print("Per bed: mean ± SD over its runs.")
    print()
    print("| bed | runs | state | ρ | f_b | ρ_b (bulk) | ρ_w (wall zone) |")
    print("|---|---|---|---|---|---|---|")
    for bed, states in table.items():
        for state in STATES:
            rows = states[state]
            print(f"| {bed} | {len(rows)} | {state} | " +
                  " | ".join(_mean_sd([r[key] for r in rows]) for key in ("rho", "f_b", "rho_b", "rho_w")) + " |")
    beds = sorted(table, key=lambda b: np.mean([r["f_b"] for r in table[b]["first loaded"]]))
    print()
    print("The first loaded state: the difference of each larger bed from the smallest, in its three parts.")
    print()
    print("| beds | d ρ | wall share: d f_b (ρ_b − ρ_w) | bulk: f_b d ρ_b | wall zone: (1 − f_b) d ρ_w |")
    print("|---|---|---|---|---|")
    means = {b: {key: np.mean([r[key] for r in table[b]["first loaded"]])
                 for key in ("rho", "f_b", "rho_b", "rho_w", "n", "radius", "die_diameter")} for b in beds}
    small = means[beds[0]]
    for bed in beds[1:]:
        large = means[bed]
        mid = {key: 0.5 * (small[key] + large[key]) for key in small}
        parts = ((large["f_b"] - small["f_b"]) * (mid["rho_b"] - mid["rho_w"]),
                 mid["f_b"] * (large["rho_b"] - small["rho_b"]),
                 (1 - mid["f_b"]) * (large["rho_w"] - small["rho_w"]))
        print(f"| {beds[0]} → {bed} | {large['rho'] - small['rho']:+.4f} | " +
              " | ".join(f"{p:+.4f}" for p in parts) + " |")
    if args.predict:
        predict(means, beds, args.predict)
    if args.recording:
        print()
        print(f"{args.recording}: the deposited state and the last three records.")
        print()
        print("| record | ρ | f_b | ρ_b (bulk) | ρ_w (wall zone) |")
        print("|---|---|---|---|---|")
        with compacta.open(args.recording) as rec:
            for k in (0, len(rec) - 3, len(rec) - 2, len(rec) - 1):
                z = zones(rec, k, cells)
                print(f"| {k} | {z['rho']:.4f} | {z['f_b']:.4f} | {z['rho_b']:.4f} | {z['rho_w']:.4f} |")


if __name__ == "__main__":
    main()
