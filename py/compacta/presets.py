"""The study's three beds (SPEC 1), deposited once and cached on disk.

    bed = compacta.presets.bed("6k", seed=1)     # N = 6512, D = 10 mm, R = 220 um

A campaign asks for the same bed from many workers: the first builds it under a file lock, the others wait
and read it. The cache directory is `cache_dir`, else $COMPACTA_CACHE, else ~/.cache/compacta/beds; a file
is keyed by method, N, D, R, seed, the deposition's algorithm version and, for a polydisperse bed, the
radius spread and distribution.
The bed files themselves (format, reader, writer): compacta.bed_file.
"""
from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
from pathlib import Path

from . import packing
from .bed import Bed
from .bed_file import BedFileError, bed_file_load, bed_file_save  # noqa: F401 - presets.bed_file_load, ...

PRESETS = {
    "6k": dict(n=6512, die_diameter=10e-3, radius=220e-6),
    "20k": dict(n=22180, die_diameter=15e-3, radius=220e-6),
    "40k": dict(n=39914, die_diameter=10e-3, radius=125e-6),
}



def preset(name: str) -> dict:
    """Parameters (n, die_diameter, radius) of a preset; ValueError naming the presets for another name."""
    try:
        return dict(PRESETS[name])
    except (KeyError, TypeError):
        raise ValueError(f"unknown bed preset {name!r}; presets are {', '.join(PRESETS)}") from None


def default_cache_dir() -> Path:
    env = os.environ.get("COMPACTA_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "compacta" / "beds"


def cache_path(n, die_diameter, radius, seed=None, cache_dir=None, radius_spread=0.0,
               radius_distribution="uniform") -> Path:
    """Where the cached ballistic bed with these parameters lives (a readable name plus a digest of the exact
    values, so beds whose sizes print alike never share a file). A monodisperse bed (zero spread) keeps the
    name it has always had."""
    n, die_diameter, radius, seed = packing.validate(n, die_diameter, radius, seed)
    spread, distribution = packing.validate_spread(radius_spread, radius_distribution, radius, die_diameter)
    exact = f"ballistic|{n}|{die_diameter.hex()}|{radius.hex()}|{seed}|{packing.ALGORITHM_VERSION}"
    poly = ""
    if spread > 0:
        exact += f"|{spread.hex()}|{distribution}"
        poly = f"-{distribution}{spread:.6g}"
    digest = hashlib.sha1(exact.encode()).hexdigest()[:10]
    name = (f"ballistic-n{n}-D{die_diameter * 1e3:.6g}mm-R{radius * 1e6:.6g}um{poly}-seed{seed}"
            f"-v{packing.ALGORITHM_VERSION}-{digest}.h5")
    return (Path(cache_dir) if cache_dir is not None else default_cache_dir()) / name


def bed(name: str, seed: int | None = None, cache_dir=None, radius_spread: float = 0.0,
        radius_distribution: str = "uniform") -> Bed:
    """The preset bed `name` ("6k", "20k", "40k") deposited with `seed` (and the radius spread, standard
    deviation / mean, of packing.deposit), built once and then read from the cache."""
    return cached_deposit(**preset(name), seed=seed, cache_dir=cache_dir, radius_spread=radius_spread,
                          radius_distribution=radius_distribution)


def bed_from_spec(spec: str, radius: float = 220e-6, seed: int | None = None, cache_dir=None,
                  radius_spread: float = 0.0, radius_distribution: str = "uniform") -> Bed:
    """A preset name ("6k", "20k", "40k") or "N:D" (N spheres of mean radius `radius` in a die of diameter D
    metres), as the benchmarks take it on their command lines; cached like `bed`."""
    poly = dict(radius_spread=radius_spread, radius_distribution=radius_distribution)
    if spec in PRESETS:
        return bed(spec, seed=seed, cache_dir=cache_dir, **poly)
    try:
        n, d = spec.split(":")
        n, d = int(n), float(d)
    except ValueError:
        raise ValueError(f"bed {spec!r}: expected a preset ({', '.join(PRESETS)}) or N:D, e.g. 1000:5.4e-3") from None
    return cached_deposit(n, d, radius, seed=seed, cache_dir=cache_dir, **poly)


def cached_deposit(n, die_diameter, radius, seed=None, cache_dir=None, radius_spread=0.0,
                   radius_distribution="uniform") -> Bed:
    """packing.deposit with an on-disk cache; info["cache"] says whether it was "built" or "loaded"."""
    n, die_diameter, radius, seed = packing.validate(n, die_diameter, radius, seed)
    path = cache_path(n, die_diameter, radius, seed, cache_dir, radius_spread, radius_distribution)
    spread, distribution = packing.validate_spread(radius_spread, radius_distribution)
    _cache_folder(path.parent)
    with _locked(path.with_name(path.name + ".lock")):
        if path.exists():
            try:
                loaded = bed_file_load(path)
                if _matches(loaded, n, die_diameter, radius, seed, spread, distribution):
                    loaded.info["cache"] = "loaded"
                    return loaded
            except BedFileError:
                pass  # a damaged cache entry is rebuilt below
        built = packing.deposit(n, die_diameter, radius, seed, radius_spread=spread, radius_distribution=distribution)
        bed_file_save(built, path)
        built.info["cache"] = "built"
        return built


def _cache_folder(folder: Path) -> None:
    """Creates the cache folder if need be; ValueError naming it (and how to choose another) if it cannot be."""
    hint = "give --cache-dir (or set $COMPACTA_CACHE to) a writable folder, or --no-cache"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ValueError(f"bed cache {folder} exists and is not a folder; {hint}") from None
    except OSError as err:
        raise ValueError(f"bed cache {folder}: cannot create it ({err.strerror or err}); {hint}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"bed cache {folder} is not writable; {hint}")


def _matches(b: Bed, n, die_diameter, radius, seed, spread=0.0, distribution="uniform") -> bool:
    same_radii = (b.info.get("radius_spread", 0.0) == spread
                  and (spread == 0 or b.info.get("radius_distribution") == distribution))
    return (b.method == "ballistic" and b.n == n and b.die_diameter == float(die_diameter)
            and b.radius == float(radius) and b.seed == seed and same_radii
            and b.info.get("algorithm_version") == packing.ALGORITHM_VERSION)


@contextlib.contextmanager
def _locked(lock_path: Path):
    # One builder per bed: the others block here, then find the finished file.
    with open(lock_path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
