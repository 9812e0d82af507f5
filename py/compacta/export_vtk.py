"""ParaView output of a recording: `export(rec, directory)` writes its VTK files and .pvd collections
(compacta.interchange.vtk_file describes them)::

    compacta export run.h5 --vtk out/      # then: paraview out/run.pvd (or out/run_rho.pvd)
"""
from __future__ import annotations

import os

from . import recording as recording_module
from .interchange import export_records
from .interchange.vtk_file import PARTS, parse_records  # noqa: F401 - compacta.export_vtk.PARTS, parse_records


def export(rec, directory, records=None, order: bool = True, name: str | None = None, progress=None,
           cells: bool = True) -> str:
    """Write the VTK files of the chosen records (list of indices; None: all) into directory and the
    .pvd collections that name them; returns the path of RUN.pvd (time = step). rec: an open Recording or a
    path."""
    owned = isinstance(rec, (str, os.PathLike))
    rec = recording_module.open(rec) if owned else rec
    try:
        chosen = list(range(len(rec))) if records is None else [rec._index(k) for k in records]
        name = name or os.path.splitext(os.path.basename(rec.path))[0]
        written = export_records(rec, chosen, {"vtk": directory}, order=order, progress=progress, vtk_name=name,
                                 cells=cells)
        return written["vtk"]
    finally:
        if owned:
            rec.close()
