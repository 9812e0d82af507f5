"""`compacta deposit --preset 6k --seed 1 --out bed.h5`: build (or read from the cache) a ballistic bed.

`--preset` names a bed of SPEC 1; `--n/--diameter/--radius` give any other (lengths in metres, or with a
unit: 10mm, 220um). `--radius-spread 0.03` deposits polydisperse radii (mean R, standard deviation 3 % of
it). dispatch.py registers it with add_parser(subparsers); `python -m compacta.cli.deposit` runs it alone.
"""
from __future__ import annotations

import argparse
import re
import sys
import time

from .. import packing, presets, validation
from ..compiled import engine_default
from ..presets import PRESETS, preset
from .options import add_command, run_alone

_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "micron": 1e-6}


def _length(text: str) -> float:
    match = re.fullmatch(r"\s*([-+0-9.eE]+)\s*([a-zµ]*)\s*", text)
    if not match or match.group(2) not in ("",) + tuple(_UNITS):
        raise argparse.ArgumentTypeError(f"a length in metres or with a unit (m, mm, um), got {text!r}")
    try:
        return float(match.group(1)) * _UNITS.get(match.group(2), 1.0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a length in metres or with a unit (m, mm, um), got {text!r}") from None


def configure(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    parser.add_argument("--preset", choices=list(PRESETS), help="one of the study's beds (SPEC 1)")
    parser.add_argument("--n", type=int, help="number of spheres (instead of --preset)")
    parser.add_argument("--diameter", type=_length, help="die diameter D, e.g. 10mm (instead of --preset)")
    parser.add_argument("--radius", type=_length, help="sphere radius R, e.g. 220um (instead of --preset)")
    seed = engine_default(lambda engine: engine.BallisticDeposition.Params().seed)  # written once, in C++
    parser.add_argument("--seed", type=int, default=seed, help=f"random seed (default {seed})")
    parser.add_argument("--radius-spread", type=float, default=0.0,
                        help="standard deviation / mean of the sphere radii (default 0: monodisperse)")
    parser.add_argument("--radius-distribution", default="uniform",
                        help="uniform (default) or normal (truncated at +-3 sd) radii, with --radius-spread")
    parser.add_argument("--out", metavar="BED.h5", help="also write the bed to this file")
    parser.add_argument("--no-cache", action="store_true",
                        help="deposit afresh; do not read or write the bed cache ($COMPACTA_CACHE)")
    parser.add_argument("--cache-dir", help="bed cache directory (default $COMPACTA_CACHE or ~/.cache/compacta/beds)")
    parser.set_defaults(func=main)
    return parser


def add_parser(subparsers):
    return add_command(subparsers, "deposit", "ballistic deposition of a bed in the die", __doc__, configure)


def parameters(args) -> dict:
    """n, die_diameter, radius from --preset or from --n/--diameter/--radius (ValueError if mixed or partial)."""
    custom = [args.n, args.diameter, args.radius]
    if args.preset is not None:
        if any(v is not None for v in custom):
            raise ValueError("give either --preset or --n/--diameter/--radius, not both")
        return preset(args.preset)
    if any(v is None for v in custom):
        raise ValueError("give --preset, or all of --n, --diameter and --radius")
    return dict(n=args.n, die_diameter=args.diameter, radius=args.radius)


def main(args) -> int:
    try:
        params = parameters(args)
        if args.preset is None:
            packing.validate(params["n"], params["die_diameter"], params["radius"], args.seed)
            validation.memory(params["n"], params["die_diameter"], params["radius"], "the bed")
        packing.validate_spread(args.radius_spread, args.radius_distribution, params["radius"],
                                params["die_diameter"])
        poly = dict(radius_spread=args.radius_spread, radius_distribution=args.radius_distribution)
        if args.out:
            validation.output_path(args.out, "--out")
        started = time.perf_counter()
        if args.no_cache:
            bed = packing.deposit(**params, seed=args.seed, **poly)
            bed.info["cache"] = "not used"
        else:
            bed = presets.cached_deposit(**params, seed=args.seed, cache_dir=args.cache_dir, **poly)
        wall_seconds = time.perf_counter() - started
        if args.out:
            presets.bed_file_save(bed, args.out)
    except (ValueError, OSError) as err:
        print(f"compacta deposit: error: {err}", file=sys.stderr)
        return 2
    print(summary(bed, args.preset, wall_seconds, args.out))
    return 0


def summary(bed, name, wall_seconds, out=None) -> str:
    r = bed.radius
    coord = packing.coordination(bed)
    label = f"{name} " if name else ""
    lines = [f"compacta deposit: {label}N = {bed.n}, D = {bed.die_diameter * 1e3:.6g} mm, R = {r * 1e6:.6g} um, "
             f"seed {bed.seed}"
             + (f", {bed.info.get('radius_distribution', '')} radii with standard deviation "
                f"{bed.radii.std() / bed.radii.mean():.4f} of the mean ({bed.radii.min() / r:.4f}-"
                f"{bed.radii.max() / r:.4f} R)" if bed.polydisperse else ""),
             f"  bed height        H = {bed.top * 1e3:.4f} mm = {bed.top / r:.2f} R",
             f"  relative density  global {packing.global_relative_density(bed):.4f}, "
             f"bulk {_bulk(bed)} (centres >= 4R from wall and floor, 4R below H)",
             f"  coordination      {coord['z_mean']:.3f} mean, {coord['z_bulk']:.3f} bulk "
             f"(pairs within (R_i+R_j)(1+1e-6)); "
             f"floor contacts {coord['floor_contacts']}, wall contacts {coord['wall_contacts']}"]
    built = bed.info.get("cache") != "loaded"
    seconds = bed.info.get("seconds", float("nan"))
    lines.append(f"  time              {wall_seconds:.2f} s ("
                 + (f"deposited in {seconds:.2f} s" if built else f"read from the cache; deposited in {seconds:.2f} s")
                 + ")")
    if out:
        lines.append(f"  written to        {out}")
    return "\n".join(lines)


def _bulk(bed) -> str:
    """The bulk solid fraction, or why a small bed (a few spheres, a short bed) has no bulk region."""
    try:
        return f"{packing.bulk_solid_fraction(bed):.4f}"
    except ValueError:
        return "none: the bed is too small to have a bulk region"


if __name__ == "__main__":
    run_alone("compacta deposit", configure, main)
