"""Extended XYZ (the format of ASE and of OVITO's XYZ reader): one frame per record in one file.

Line 1 of a frame is N, line 2 `Lattice="..." Origin="..." Properties=species:S:1:pos:R:3:id:I:1:radius:R:1:...
step=... rho=... pbc="F F F"`, then one row per particle. OVITO maps pos, id and radius to its Position,
Particle Identifier and Radius; the other columns become particle properties, the key=value pairs global
attributes. Lattice and Origin give the die's bounding box (not periodic). SI units throughout.

The rows are written here rather than by ase.io.write: ASE's writer prints every float with %16.8f, which in
metres keeps two digits of a 1e-7 m overlap. Here floats are written with 17 significant digits (round trip
exact); tests/python/interchange/test_export_interchange.py reads the file back with ase.io.read.
"""
from __future__ import annotations

import numpy as np

from .fields import box
from .text_writer import TextWriter


def _kind(values: np.ndarray) -> str:
    return "I" if values.dtype.kind in "iu" else "R"


def _format(value) -> str:
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return repr(float(value))


class ExtxyzWriter(TextWriter):
    suffix = ".xyz"

    def write(self, state, fields: dict, values: dict):
        (xlo, xhi), (ylo, yhi), (zlo, zhi) = box(state)
        lattice = f"{xhi - xlo!r} 0 0 0 {yhi - ylo!r} 0 0 0 {zhi - zlo!r}"
        properties = ["species:S:1", "pos:R:3"] + [f"{name}:{_kind(v)}:1" for name, v in fields.items()]
        info = " ".join(f"{key}={_format(v)}" for key, v in values.items())
        self._file.write(f"{state.n}\nLattice=\"{lattice}\" Origin=\"{xlo!r} {ylo!r} {zlo!r}\" "
                         f"Properties={':'.join(properties)} {info} pbc=\"F F F\"\n")
        self.write_rows([state.positions[:, 0], state.positions[:, 1], state.positions[:, 2], *fields.values()],
                        prefix="X ")
