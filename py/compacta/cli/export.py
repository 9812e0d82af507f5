"""`compacta export`: write a recording for ParaView (VTK), OVITO and ASE (extended XYZ), LAMMPS or HOOMD-blue."""
from __future__ import annotations

import os

from .. import recording, validation
from ..interchange.vtk_file import PARTS, parse_records
from ..interchange import export_records
from ..progress import progress


def add_parser(sub):
    p = sub.add_parser("export", help="write a recording for ParaView (VTK), OVITO and ASE (extended XYZ), LAMMPS "
                                      "(dump) or HOOMD-blue (GSD)",
                       description="Per recorded step the particles with their ids and fields (radius, contacts, "
                                   "summed overlap, force sum, net force, wall contacts and force, bulk and "
                                   "rattler flags, q6, local density and cell volume). VTK adds the contact "
                                   "network, the wall contacts and the walls, with RUN.pvd (time = step), "
                                   "RUN_rho.pvd and RUN_travel.pvd (time = rho, punch travel). Give one or more "
                                   "outputs.")
    p.add_argument("recording", help="RUN.h5 written by compacta compact or an Hdf5Recorder")
    p.add_argument("--vtk", metavar="DIR", help="directory for the .vtp files and the .pvd collections")
    p.add_argument("--xyz", metavar="FILE.xyz", help="extended XYZ, one frame per record (OVITO, ASE)")
    p.add_argument("--lammps", metavar="FILE.dump", help="LAMMPS dump text, one snapshot per record")
    p.add_argument("--gsd", metavar="FILE.gsd", help="GSD (HOOMD-blue; OVITO), one frame per record")
    p.add_argument("--records", default="all", help="'all' (default), a:b[:c], or a comma list of record indices")
    p.add_argument("--no-order", action="store_true", help="leave out the q6 order field (saves its cost)")
    p.add_argument("--no-cells", action="store_true",
                   help="leave out the Laguerre-cell fields local_density and cell_volume (saves their cost)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=_export)


def _export(args) -> int:
    outputs = {fmt: getattr(args, fmt) for fmt in ("vtk", "xyz", "lammps", "gsd") if getattr(args, fmt)}
    if not outputs:
        raise ValueError("give at least one output: --vtk DIR, --xyz FILE, --lammps FILE or --gsd FILE")
    for fmt, path in outputs.items():
        if fmt == "vtk":
            validation.output_folder(path, "--vtk")
        else:
            validation.output_path(path, f"--{fmt}", inputs=[args.recording])
    with recording.open(args.recording) as rec:
        records = parse_records(args.records, len(rec))
        name = os.path.splitext(os.path.basename(rec.path))[0]
        with progress("export", "record", args.quiet) as tick:
            written = export_records(rec, records, outputs, order=not args.no_order, progress=tick, vtk_name=name,
                                     cells=not args.no_cells)
    for fmt, path in written.items():
        what = f"{len(PARTS) * len(records)} .vtp files and the .pvd collections, " if fmt == "vtk" else ""
        print(f"wrote {len(records)} records as {fmt}: {what}{path}")
    return 0
