"""The study's three beds (SPEC 1), deposited once and cached on disk.

    bed = compacta.presets.bed("6k", seed=1)     # N = 6512, D = 10 mm, R = 220 um

A campaign asks for the same bed from many workers: the first builds it under a file lock, the others wait
and read it. The cache directory is `cache_dir`, else $COMPACTA_CACHE, else ~/.cache/compacta/beds; a file
is keyed by method, N, D, R, seed, the deposition's algorithm version and, for a polydisperse bed, the
radius spread and distribution.

Bed file format (version 1 for a monodisperse bed, 2 for a polydisperse one), HDF5:

    /compacta        group, attrs: format = "compacta-bed", format_version = 1 or 2, method (str,
                     "ballistic", ...), n (int), radius [m] (the mean radius), die_diameter [m], seed (int,
                     -1 when there is none)
    /positions       float64 [N, 3], attr unit = "m": sphere centres; die axis x = y = 0, floor z = 0
    /radii           version 2 only: float64 [N], attr unit = "m": each sphere's radius
    /info            group: bed.info; scalars (numbers, strings) as attrs, arrays as datasets. For ballistic
                     beds: supports int32 [N, 3] (sphere index, -1 floor, -2 die wall, -3 none),
                     support_count int32 [N], seconds, redraws, segments, max_segments, algorithm_version;
                     for polydisperse ones also radius_spread and radius_distribution
"""
from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import tempfile
from pathlib import Path

import h5py
import numpy as np

from . import packing
from .bed import Bed

PRESETS = {
    "6k": dict(n=6512, die_diameter=10e-3, radius=220e-6),
    "20k": dict(n=22180, die_diameter=15e-3, radius=220e-6),
    "40k": dict(n=39914, die_diameter=10e-3, radius=125e-6),
}

FORMAT_NAME = "compacta-bed"
FORMAT_VERSION = 2          # the newest this reader reads; a monodisperse bed is still written as version 1
READABLE_VERSIONS = (1, 2)


class BedFileError(ValueError):
    """A file that is not a readable compacta bed."""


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


def bed_file_save(b: Bed, path) -> None:
    """Write `b` to `path` in the bed format above, atomically: a temporary file in the same directory is
    renamed over `path`, so readers never see a half-written bed."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=path.name + ".", suffix=".tmp")
    os.close(fd)
    try:
        with h5py.File(tmp, "w", libver="latest") as f:  # checksummed metadata: damage is detected on reading
            meta = f.create_group("compacta")
            meta.attrs.update(format=FORMAT_NAME, format_version=2 if b.polydisperse else 1, method=b.method,
                              n=b.n, radius=b.radius, die_diameter=b.die_diameter,
                              seed=-1 if b.seed is None else int(b.seed))
            f.create_dataset("positions", data=b.positions).attrs["unit"] = "m"
            if b.polydisperse:
                f.create_dataset("radii", data=b.radii).attrs["unit"] = "m"
            info = f.create_group("info")
            for key, value in b.info.items():
                if key == "cache":
                    continue
                if isinstance(value, np.ndarray):
                    info.create_dataset(key, data=value)
                elif isinstance(value, (bool, int, float, str, np.generic)):
                    info.attrs[key] = value
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a shared cache must be readable
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _scalar(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def bed_file_load(path) -> Bed:
    """Read a bed file; BedFileError names what is wrong with a missing, foreign or damaged file."""
    path = Path(path)
    if not path.exists():
        raise BedFileError(f"{path}: no such file")
    try:
        f = h5py.File(path, "r", locking=False)
    except OSError as err:
        raise BedFileError(f"{path}: not an HDF5 file ({err})") from None
    with f:
        try:  # open every object once: a damaged object header (checksummed) fails here, not silently later
            f.visititems(lambda name, obj: None)
        except (OSError, KeyError, ValueError, RuntimeError) as err:
            raise BedFileError(f"{path}: damaged HDF5 file ({err})") from None
        meta = f.get("compacta")
        if not isinstance(meta, h5py.Group) or _scalar(meta.attrs.get("format", "")) != FORMAT_NAME:
            raise BedFileError(f"{path}: not a compacta bed (no /compacta group with format = '{FORMAT_NAME}')")
        version = _scalar(meta.attrs.get("format_version", -1))
        if version not in READABLE_VERSIONS:
            raise BedFileError(f"{path}: bed format version {version}, this reader reads versions "
                               f"{', '.join(map(str, READABLE_VERSIONS))}")
        missing = [k for k in ("radius", "die_diameter", "seed", "method") if k not in meta.attrs]
        if missing:
            raise BedFileError(f"{path}: /compacta lacks attribute(s) {', '.join(missing)}")
        for key in ("radius", "die_diameter", "seed", "n"):
            value = _scalar(meta.attrs[key]) if key in meta.attrs else 0
            if isinstance(value, (str, bool)) or not isinstance(value, (int, float)):
                raise BedFileError(f"{path}: /compacta@{key} is {value!r}, not a number (damaged file)")
        data = f.get("positions")
        if not isinstance(data, h5py.Dataset):
            raise BedFileError(f"{path}: no /positions dataset")
        if data.ndim != 2 or data.shape[1] != 3:
            raise BedFileError(f"{path}: /positions has shape {data.shape}, expected (N, 3)")
        if "n" in meta.attrs and int(meta.attrs["n"]) != data.shape[0]:
            raise BedFileError(f"{path}: /compacta says n = {int(meta.attrs['n'])} but /positions has "
                               f"{data.shape[0]} rows")
        try:
            positions = np.asarray(data[()], dtype=float)
        except (OSError, ValueError) as err:
            raise BedFileError(f"{path}: /positions cannot be read ({err})") from None
        radii = None
        if version >= 2:
            data = f.get("radii")
            if not isinstance(data, h5py.Dataset) or data.shape != (positions.shape[0],):
                raise BedFileError(f"{path}: a version 2 bed needs /radii of shape ({positions.shape[0]},)")
            try:
                radii = np.asarray(data[()], dtype=float)
            except (OSError, ValueError) as err:
                raise BedFileError(f"{path}: /radii cannot be read ({err})") from None
        info = {}
        group = f.get("info")
        if isinstance(group, h5py.Group):
            info.update({k: _scalar(v) for k, v in group.attrs.items()})
            info.update({k: np.asarray(v[()]) for k, v in group.items() if isinstance(v, h5py.Dataset)})
        seed = int(_scalar(meta.attrs["seed"]))
        try:
            return Bed(positions, float(meta.attrs["radius"]), float(meta.attrs["die_diameter"]),
                       seed=None if seed < 0 else seed, method=str(_scalar(meta.attrs["method"])), info=info,
                       radii=radii)
        except ValueError as err:
            raise BedFileError(f"{path}: {err}") from None
