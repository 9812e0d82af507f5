"""Bed files: the one reader (bed_file_load) and writer (bed_file_save, atomic) of a deposited bed on disk,
used by the bed cache (presets.py), `compacta deposit --out` and `compacta compact --bed`.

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

from pathlib import Path

import h5py
import numpy as np

from .atomic import replacing
from .bed import Bed

FORMAT_NAME = "compacta-bed"
FORMAT_VERSION = 2          # the newest this reader reads; a monodisperse bed is still written as version 1
READABLE_VERSIONS = (1, 2)


class BedFileError(ValueError):
    """A file that is not a readable compacta bed."""


def bed_file_save(b: Bed, path) -> None:
    """Write `b` to `path` in the bed format above, atomically: a temporary file in the same directory is
    renamed over `path`, so readers never see a half-written bed."""
    path = Path(path)
    with replacing(path, path.name + ".", ".tmp") as tmp:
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
