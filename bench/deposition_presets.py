"""Deposit the study's three beds, time them, measure them, and write studies/deposition.md.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/deposition_presets.py [--seeds 1,2,3,4,5] [--out studies/deposition.md]

Every bed is deposited afresh (the cache is not used), so the times are deposition times.
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import shlex
import statistics
import sys
import time
from pathlib import Path

from machine import commit, cpu  # bench/machine.py: scripts run from bench/

from compacta import packing, presets

ROOT = Path(__file__).resolve().parent.parent


def measure(name: str, seed: int) -> dict:
    params = presets.preset(name)
    started = time.perf_counter()
    bed = packing.deposit(**params, seed=seed)
    seconds = time.perf_counter() - started
    coord = packing.coordination(bed)
    geometry = packing.check_geometry(bed)
    supports = packing.check_supports(bed)
    return dict(name=name, seed=seed, bed=bed, seconds=seconds, height=bed.top, height_r=bed.top / bed.radius,
                glob=packing.global_relative_density(bed), bulk=packing.bulk_solid_fraction(bed),
                bulk_deep=packing.bulk_solid_fraction(bed, top_gap=8.0), **coord, **geometry,
                floating=len(supports["floating"]), redraws=bed.info["redraws"])


def table(rows, columns):
    head = "| " + " | ".join(c[0] for c in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(c[1](r) for c in columns) + " |" for r in rows]
    return "\n".join([head, rule] + body)


MAIN_COLUMNS = [
    ("preset", lambda r: f"`{r['name']}`"),
    ("N", lambda r: f"{r['bed'].n}"),
    ("D / R", lambda r: f"{r['bed'].die_diameter / r['bed'].radius:.1f}"),
    ("time [s]", lambda r: f"{r['seconds']:.2f}"),
    ("H_bed [mm]", lambda r: f"{r['height'] * 1e3:.3f}"),
    ("H_bed / R", lambda r: f"{r['height_r']:.2f}"),
    ("global ρ", lambda r: f"{r['glob']:.4f}"),
    ("bulk φ (4R)", lambda r: f"{r['bulk']:.4f}"),
    ("bulk φ (8R below top)", lambda r: f"{r['bulk_deep']:.4f}"),
    ("Z mean", lambda r: f"{r['z_mean']:.3f}"),
    ("Z bulk", lambda r: f"{r['z_bulk']:.3f}"),
    ("floor / wall contacts", lambda r: f"{r['floor_contacts']} / {r['wall_contacts']}"),
    ("max overlap / R", lambda r: f"{r['max_overlap']:.1e}"),
    ("max die excess / R", lambda r: f"{r['max_die_excess']:.1e}"),
    ("floating", lambda r: f"{r['floating']}"),
    ("redraws", lambda r: f"{r['redraws']}"),
]


def spread(rows, key, digits=4):
    values = [r[key] for r in rows]
    if len(values) == 1:
        return f"{values[0]:.{digits}f}"
    return f"{statistics.mean(values):.{digits}f} ± {statistics.stdev(values):.{digits}f}"


def profile_table(bed) -> str:
    z, core, ring = packing.density_profile(bed, bins=int(round(bed.top / bed.radius / 4)))
    lines = ["| z / R | core φ (r ≤ R_D − 4R) | wall annulus φ |", "|---|---|---|"]
    lines += [f"| {zz / bed.radius:.1f} | {c:.3f} | {w:.3f} |" for zz, c, w in zip(z, core, ring)]
    return "\n".join(lines)


def write(rows_by_seed, seeds, out: Path, command: str):
    first = [r for r in rows_by_seed if r["seed"] == seeds[0]]
    text = [
        "# Ballistic deposition: the study's three beds",
        "",
        f"Measured {datetime.date.today().isoformat()} at {commit()} on {cpu()}, Debian's Python "
        f"{platform.python_version()}, by\n\n    {command}\n",
        "Every bed is deposited afresh (no cache). Times are wall-clock for `compacta.packing.deposit`, the "
        f"C++ deposition, single-threaded; the 1-minute load average was {LOAD:.1f} when the run began "
        "(other work shares the cores, so the times are upper bounds).",
        "",
        "## Method (pkg/packing, SPEC 6)",
        "",
        "Spheres are dropped one at a time at a uniformly random (x, y) in the die (r⊥ ≤ R_D − R; rejection "
        "sampling from a seeded `std::mt19937_64`, doubles made from the top 53 bits, so a seed gives the same "
        "bed bit for bit on any standard library). A sphere falls vertically to its first contact, then rolls "
        "without friction by steepest descent: gravity is projected on the cone of directions the touching "
        "supports (spheres, floor, die wall) allow, and the supports that carry load define the path — down a "
        "meridian of one sphere to its equator, down the circle of centres touching two spheres until one "
        "of them stops carrying load (the loads are linear in height on that circle, so the release point is "
        "closed-form), or down the curve touching a sphere and the die wall to the sphere's equator. A "
        "sphere stops when three supports hold it (gravity in the cone of their normals) or when it touches "
        "the floor. Obstacles along a path are found by conservative advancement (steps no longer than the "
        "current gap, so no crossing is skipped) and bisection; neighbours come from a uniform grid of "
        "cells of edge 2R. Drops that round-off defeats (bounded iterations, a final overlap check at "
        "5·10⁻¹⁰ R) are drawn again and counted as redraws.",
        "",
        "## Definitions",
        "",
        "- global ρ = N (4/3)πR³ / (π R_D² H_bed), H_bed = max z + R (where the upper punch starts);",
        "- bulk φ: solid volume inside the core region over its volume; the region is the set of centres "
        "at least 4R from the die wall and the floor and 4R below H_bed (SPEC 5's Gap). Spheres cut by the "
        "region are counted by their exact share (spherical segments, and a Gauss–Legendre quadrature in "
        "height of the exact disc–disc overlap for spheres cut by the region's cylinder). "
        "The column \"8R below top\" lowers the region's top to H_bed − 8R: the free surface of a "
        "rolling deposit is rough, and its loose layer still reaches 4–8R below the highest sphere, as "
        "the profile below shows;",
        "- Z: geometric coordination, pairs with |x_i − x_j| ≤ 2R(1 + 10⁻⁶); Z mean = 2·pairs/N, Z bulk = "
        "mean over spheres centred in the core region; floor and wall contacts (gap ≤ 10⁻⁶ R) separately;",
        "- floating: spheres neither on the floor nor held by what they touch, checked independently of "
        "what the deposition reports (non-negative least squares of gravity on the contact normals of "
        "earlier spheres, floor and wall).",
        "",
        f"## Seed {seeds[0]}",
        "",
        table(first, MAIN_COLUMNS),
        "",
    ]
    if len(seeds) > 1:
        text += [f"## Seeds {', '.join(map(str, seeds))}: mean ± standard deviation", ""]
        rows = []
        for name in presets.PRESETS:
            mine = [r for r in rows_by_seed if r["name"] == name]
            rows.append(dict(name=name, seconds=spread(mine, "seconds", 2), glob=spread(mine, "glob"),
                             bulk=spread(mine, "bulk"), bulk_deep=spread(mine, "bulk_deep"),
                             z_bulk=spread(mine, "z_bulk", 3), height_r=spread(mine, "height_r", 2),
                             floating=sum(r["floating"] for r in mine), redraws=sum(r["redraws"] for r in mine),
                             overlap=max(r["max_overlap"] for r in mine)))
        text += [table(rows, [("preset", lambda r: f"`{r['name']}`"), ("time [s]", lambda r: r["seconds"]),
                              ("H_bed / R", lambda r: r["height_r"]), ("global ρ", lambda r: r["glob"]),
                              ("bulk φ (4R)", lambda r: r["bulk"]), ("bulk φ (8R below top)", lambda r: r["bulk_deep"]),
                              ("Z bulk", lambda r: r["z_bulk"]), ("max overlap / R", lambda r: f"{r['overlap']:.1e}"),
                              ("floating (all seeds)", lambda r: str(r["floating"])),
                              ("redraws (all seeds)", lambda r: str(r["redraws"]))]), ""]
    big = [r for r in first if r["name"] == "40k"]
    if big:
        text += ["## Solid fraction by height, `40k` seed " + str(seeds[0]), "",
                 "Slabs of 4R; the core is the bulk cylinder, the annulus the 4R next to the die wall. The wall "
                 "layering makes the annulus looser than the core over the whole height; the floor layer and "
                 "the rough top are looser still.", "", profile_table(big[0]["bed"]), ""]
    text += [
        "## Reading the numbers",
        "",
        "The bulk solid fraction sits near 0.58, the value for monodisperse rolling (sequential, "
        "steepest-descent) deposition; the global density is lower because of the loose wall layer, the "
        "floor layer and the rough top, and approaches the bulk as D/R and the bed height grow. The bulk "
        "coordination is close to 6: each sphere rests on three earlier ones and carries about three later "
        "ones.",
        "",
        "## Using the beds",
        "",
        "    bed = compacta.presets.bed(\"6k\", seed=1)      # deposited once, then read from the cache",
        "    bed = compacta.packing.deposit(n, die_diameter, radius, seed=1)",
        "    compacta deposit --preset 6k --seed 1 --out bed.h5",
        "    compacta deposit --n 2000 --diameter 8mm --radius 200um --seed 3",
        "",
        "The cache lives in `$COMPACTA_CACHE`, else `~/.cache/compacta/beds`; files are keyed by N, D, R, seed and "
        "the deposition's algorithm version, written atomically (temporary file and rename) under a file "
        "lock, so concurrent campaign workers build each bed once.",
        "",
        "## Bed file format (version 1)",
        "",
        "```",
        "/compacta        attrs: format = \"compacta-bed\", format_version = 1, method (\"ballistic\", ...), n,",
        "                 radius [m], die_diameter [m], seed (-1 when there is none)",
        "/positions       float64 [N, 3], attr unit = \"m\"; die axis x = y = 0, floor z = 0, deposition order",
        "/info            bed.info: scalars as attrs, arrays as datasets; for ballistic beds supports int32",
        "                 [N, 3] (sphere index, -1 floor, -2 die wall, -3 none), support_count int32 [N],",
        "                 seconds, redraws, segments, max_segments, algorithm_version",
        "```",
        "",
        "`compacta.presets.bed_file_load` raises `BedFileError` (a `ValueError`) naming what is wrong with a "
        "missing, foreign, other-version or damaged file.",
        "",
        "## Known limits",
        "",
        "- Dies within about 10⁻⁹ of D = 4R exactly are degenerate: a sphere on the wall and one diametrically "
        "across touch exactly, and spheres wedge between them with nearly opposite normals. Deposition "
        "completes without overlap, but a few such wedged spheres may not pass the independent support "
        "check (the wedge holds only through a normal 10⁻⁸ off horizontal). Any other die, including the "
        "single-file columns of D < 4R, passes every check.",
        "- Bit-for-bit reproducibility holds for one build: a different compiler, flags or libm may round "
        "the rolling differently.",
        "",
    ]
    out.write_text("\n".join(text))


LOAD = os.getloadavg()[0]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1", help="comma-separated seeds (the first is the main table)")
    parser.add_argument("--out", default=str(ROOT / "studies" / "deposition.md"))
    args = parser.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    rows = []
    for seed in seeds:
        for name in presets.PRESETS:
            row = measure(name, seed)
            print(f"{name} seed {seed}: {row['seconds']:.2f} s, H = {row['height_r']:.2f} R, global {row['glob']:.4f}, "
                  f"bulk {row['bulk']:.4f} (8R: {row['bulk_deep']:.4f}), Z bulk {row['z_bulk']:.3f}, "
                  f"overlap {row['max_overlap']:.1e} R, floating {row['floating']}, redraws {row['redraws']}", flush=True)
            rows.append(row)
    command = "PYTHONPATH=build/python:py /usr/bin/python3 bench/deposition_presets.py " + " ".join(
        shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    write(rows, seeds, Path(args.out), command.strip())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
