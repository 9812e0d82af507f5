"""GSD (HOOMD-blue's binary format, python3-gsd; OVITO and freud read it): one frame per record.

Per frame: configuration.step = the record's step; configuration.box = [Lx, Ly, Lz, 0, 0, 0], the die's
bounding box centred at the origin as HOOMD's box is, with `Lz = 2 max(|z_lower|, |z_upper|)` so that the
positions, kept as recorded, lie inside it; particles.position (float32, as the format stores it),
particles.diameter = 2 R, one type "sphere"; the pair contacts as bonds of type "contact" (bonds.group =
particle indices i, j). The per-particle fields go to log/particles/<name> (OVITO shows them as particle
properties), the pair contact forces to log/bonds/force [N], the per-record values to log/compacta/<name>.
Particle ids are the particle order; log/particles/id repeats them for readers that look for a column.
"""
from __future__ import annotations

import warnings

import numpy as np

from .fields import box


def _gsd():
    try:
        import gsd.hoomd
    except ImportError as err:
        raise ImportError("GSD export needs python3-gsd: apt-get install python3-gsd") from err
    return gsd.hoomd


class GsdWriter:
    suffix = ".gsd"

    def __init__(self, path: str):
        self.path = path
        self._hoomd = _gsd()
        self._file = self._hoomd.open(path, mode="wb")

    def write(self, state, fields: dict, values: dict):
        frame = self._hoomd.Snapshot()
        frame.configuration.step = int(values["step"])
        x = state.positions
        (_, half_xy), _, (lower_z, upper_z) = box(state)
        half_z = max(abs(lower_z), abs(upper_z))
        frame.configuration.box = [2 * half_xy, 2 * half_xy, 2 * half_z, 0, 0, 0]
        frame.particles.N = state.n
        frame.particles.types = ["sphere"]
        frame.particles.typeid = np.zeros(state.n, np.uint32)
        frame.particles.position = x.astype(np.float32)
        frame.particles.diameter = (2 * state.radii).astype(np.float32)
        pairs = state.pair_table
        frame.bonds.N = len(pairs["i"])
        frame.bonds.types = ["contact"]
        frame.bonds.typeid = np.zeros(frame.bonds.N, np.uint32)
        frame.bonds.group = np.column_stack([pairs["i"], pairs["j"]]).astype(np.uint32).reshape(-1, 2)
        frame.log = {f"particles/{name}": np.ascontiguousarray(v) for name, v in fields.items()}
        frame.log["bonds/force"] = np.ascontiguousarray(pairs["force"], dtype=float)
        for name, value in values.items():
            frame.log[f"compacta/{name}"] = np.array([value], np.int64 if name in ("step", "record") else float)
        with warnings.catch_warnings():
            # gsd 2.7 compares the bond type names with its numeric default through numpy.array_equiv, which
            # numpy answers with a FutureWarning; the frame is written right either way
            warnings.filterwarnings("ignore", category=FutureWarning, module="numpy")
            self._file.append(frame)

    def close(self):
        self._file.close()
