"""One pass over the chosen records of a recording feeding every requested writer: each state (and its
q6, the dearest field) is computed once whatever the number of formats."""
from __future__ import annotations

import os

from .extxyz import ExtxyzWriter
from .fields import frame_values, particle_fields, punch_travel
from .gsd_file import GsdWriter
from .lammps_dump import LammpsDumpWriter
from .vtk_file import VtkWriter
from ..recording import RecordingError

FORMATS = {"xyz": ExtxyzWriter, "lammps": LammpsDumpWriter, "gsd": GsdWriter, "vtk": None}  # vtk: VtkWriter, named
NEEDED_FIELDS = ("positions", "contacts", "walls", "punch")


def _open(fmt: str, path: str, vtk_name: str | None):
    if fmt == "vtk":
        return VtkWriter(path, vtk_name or "compaction")
    return FORMATS[fmt](path)


def export_records(rec, records, outputs: dict, order: bool = True, progress=None, vtk_name: str | None = None,
                   cells: bool = True) -> dict:
    """Writes records (indices) of an open Recording to outputs {format: path} (FORMATS' keys; for "vtk" a
    directory, whose collections are named vtk_name); returns {format: path written} (for "vtk" the .pvd
    with time = step). progress: an optional callable(done, total) after each record."""
    unknown = sorted(set(outputs) - set(FORMATS))
    if unknown:
        raise ValueError(f"unknown export format {unknown[0]!r}: choose from {', '.join(FORMATS)}")
    for field in NEEDED_FIELDS:
        if not rec.has(field):
            raise RecordingError(f"{rec.path}: export needs the '{field}' field (recorded: {', '.join(rec.fields)})")
    if not records:
        raise ValueError(f"{rec.path}: no records to export")
    travel = punch_travel(rec)
    writers = {}
    try:
        for fmt, path in outputs.items():
            writers[fmt] = _open(fmt, os.fspath(path), vtk_name)
        for done, k in enumerate(records, 1):
            state = rec[k]
            fields = particle_fields(state, order=order, cells=cells)
            values = frame_values(state, travel[state.record])
            for fmt, writer in writers.items():
                if fmt == "vtk":
                    writer.write(state, fields, values, rec.wall_kinds)
                else:
                    writer.write(state, fields, values)
            if progress:
                progress(done, len(records))
    finally:
        for writer in writers.values():
            writer.close()
    written = dict(outputs)
    if "vtk" in writers:
        written["vtk"] = writers["vtk"].collection_path()
    return written
