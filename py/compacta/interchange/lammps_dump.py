"""LAMMPS dump, text ("dump custom" layout; LAMMPS' read_dump, OVITO and other readers take it): one
snapshot per record,

    ITEM: TIMESTEP
    <the record's step>
    ITEM: NUMBER OF ATOMS
    <N>
    ITEM: BOX BOUNDS ff ff ff
    <xlo> <xhi>
    <ylo> <yhi>
    <zlo> <zhi>
    ITEM: ATOMS id type x y z radius contacts overlap_sum ...
    <one line per atom>

Atom ids count from 1, as LAMMPS requires (id = particle index + 1); every particle has type 1. The box is the
die's bounding box between the punches, its faces fixed (ff: not periodic). SI units, floats with 17
significant digits. A dump has no place for the density or the stresses: the extended XYZ and GSD files carry
them per frame.
"""
from __future__ import annotations

import numpy as np

from .fields import box
from .text_writer import TextWriter


class LammpsDumpWriter(TextWriter):
    suffix = ".dump"

    def write(self, state, fields: dict, values: dict):
        bounds = box(state)
        others = {name: v for name, v in fields.items() if name not in ("id", "radius")}
        self._file.write(f"ITEM: TIMESTEP\n{int(values['step'])}\nITEM: NUMBER OF ATOMS\n{state.n}\n"
                         "ITEM: BOX BOUNDS ff ff ff\n"
                         + "".join(f"{lo!r} {hi!r}\n" for lo, hi in bounds)
                         + "ITEM: ATOMS id type x y z radius " + " ".join(others) + "\n")
        self.write_rows([fields["id"] + 1, np.ones(state.n, np.int64), state.positions[:, 0], state.positions[:, 1],
                         state.positions[:, 2], fields["radius"], *others.values()])
