"""compacta export / render / view: look at a recording in ParaView, as a picture, or in the browser."""
from __future__ import annotations


def add_parsers(sub):
    p = sub.add_parser("export", help="write a recording as VTK files (ParaView) with one .pvd time series",
                       description="Per recorded step: the particles (radius, contacts, summed overlap, force sum, "
                                   "net force, q6, bulk and rattler flags), the contact network as lines (force, "
                                   "contact radius) and the walls as surfaces; RUN.pvd opens them as a time series.")
    p.add_argument("recording", help="RUN.h5 written by compacta compact or an Hdf5Recorder")
    p.add_argument("--vtk", metavar="DIR", required=True, help="directory for the .vtp files and the .pvd")
    p.add_argument("--records", default="all", help="'all' (default), a:b[:c], or a comma list of record indices")
    p.add_argument("--no-order", action="store_true", help="leave out the q6 order field (saves its cost)")
    p.set_defaults(func=_export)


def _export(args) -> int:
    from . import export_vtk, recording
    with recording.open(args.recording) as rec:
        records = export_vtk.parse_records(args.records, len(rec))
        pvd = export_vtk.export(rec, args.vtk, records=records, order=not args.no_order)
    print(f"wrote {len(records)} records ({3 * len(records)} .vtp files) and {pvd}")
    return 0
