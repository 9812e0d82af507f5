"""compacta export / render / view: look at a recording in ParaView, as a picture, or in the browser."""
from __future__ import annotations

import os

from .export_vtk import PARTS


def add_parsers(sub):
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
    add_render_parser(sub)
    add_view_parser(sub)


def _export(args) -> int:
    from . import export_vtk, recording, validation
    from .interchange import export_records
    from .progress import progress
    outputs = {fmt: getattr(args, fmt) for fmt in ("vtk", "xyz", "lammps", "gsd") if getattr(args, fmt)}
    if not outputs:
        raise ValueError("give at least one output: --vtk DIR, --xyz FILE, --lammps FILE or --gsd FILE")
    for fmt, path in outputs.items():
        if fmt == "vtk":
            validation.output_folder(path, "--vtk")
        else:
            validation.output_path(path, f"--{fmt}", inputs=[args.recording])
    with recording.open(args.recording) as rec:
        records = export_vtk.parse_records(args.records, len(rec))
        name = os.path.splitext(os.path.basename(rec.path))[0]
        with progress("export", "record", args.quiet) as tick:
            written = export_records(rec, records, outputs, order=not args.no_order, progress=tick, vtk_name=name,
                                     cells=not args.no_cells)
    for fmt, path in written.items():
        what = f"{len(PARTS) * len(records)} .vtp files and the .pvd collections, " if fmt == "vtk" else ""
        print(f"wrote {len(records)} records as {fmt}: {what}{path}")
    return 0


def add_state_choice(p):
    """--record / --step / --rho: which recorded state a command looks at (default the last)."""
    which = p.add_mutually_exclusive_group()
    which.add_argument("--record", type=int, default=None, help="record index (negative from the end; default -1)")
    which.add_argument("--step", type=int, default=None, help="the recorded step (steps count from 0, as the compaction curve prints them)")
    which.add_argument("--rho", type=float, default=None, help="the record nearest this relative density")


def chosen_state(rec, args):
    try:
        if args.step is not None:
            return rec.at(step=args.step)
        if args.rho is not None:
            return rec.at(rho=args.rho)
        return rec[-1 if args.record is None else args.record]
    except (IndexError, KeyError) as err:      # the CLI reports ValueErrors as bad input
        raise ValueError(str(err).strip("'\"")) from None


def add_render_parser(sub):
    from .render import COLORINGS
    p = sub.add_parser("render", help="draw a recorded state as shaded spheres into a PNG (no display needed)",
                       description="Ray-cast shaded spheres (orthographic, depth-buffered) coloured by a "
                                   "quantity; optionally cut open along the die axis and with the force "
                                   "network of the slice through the axis.")
    p.add_argument("recording", help="RUN.h5")
    add_state_choice(p)
    p.add_argument("--out", default="bed.png", help="PNG to write (default bed.png)")
    p.add_argument("--color", choices=list(COLORINGS), default="force",
                   help="force (sum of contact forces), overlap (summed overlap / R), coordination (non-zero "
                        "contacts), order (q6), height (z), density (local density in the Laguerre cell)")
    p.add_argument("--cut", action="store_true", help="remove the particles at y > 0: look at the cut face")
    p.add_argument("--force-network", action="store_true",
                   help="draw the contacts of the slice |y| < R (with --cut: -R < y <= 0) as lines whose width "
                        "follows the force, over the slice's spheres only")
    p.add_argument("--width", type=int, default=1200, help="image width of the bed in pixels (default 1200)")
    p.add_argument("--elevation", type=float, default=None,
                   help="camera elevation in degrees (default 20, or 0 with --cut / --force-network)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=_render)


MAX_RENDER_WIDTH = 20_000  # pixels: the ray caster holds a few arrays of width x height doubles


def _render(args) -> int:
    from . import recording, validation
    from .progress import progress
    from .render import render
    validation.output_path(args.out, "--out", inputs=[args.recording])
    if not args.out.lower().endswith(".png"):
        raise ValueError(f"--out {args.out}: give a file name ending in .png (the image is a PNG)")
    validation.integer("--width", args.width, 16, MAX_RENDER_WIDTH)
    if args.elevation is not None:
        validation.finite("--elevation", args.elevation, -90.0, 90.0, low_open=False, high_open=False)
    with recording.open(args.recording) as rec:
        state = chosen_state(rec, args)
        with progress("render", "sphere", args.quiet) as tick:
            info = render(state, args.out, color=args.color, cut=args.cut, force_network=args.force_network,
                          width=args.width, elevation=args.elevation, progress=tick)
    print(f"wrote {args.out}: record {state.record} (step {state.step}, rho = {state.rho:.4f}), "
          f"{info['width']} x {info['height']} px bed, {info['drawn']} spheres drawn, {info['visible']} visible"
          + (f", {info['lines']} force-network lines" if args.force_network else ""))
    return 0


def add_view_parser(sub):
    p = sub.add_parser("view", help="serve a recording to the browser: the bed in 3D, a record slider, curves",
                       description="Serves a page on localhost: the bed as instanced three.js spheres, a record "
                                   "slider, a colouring choice, the compaction curve and Z(rho). States are sent "
                                   "one at a time on request.")
    p.add_argument("recording", help="RUN.h5")
    p.add_argument("--port", type=int, default=8765,
                   help="port on localhost, 0 to 65535 (default 8765; 0 picks a free one)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.set_defaults(func=_view)


def _view(args) -> int:
    from . import validation
    from .viewer import ViewerServer
    validation.integer("--port", args.port, 0, 65535)
    server = ViewerServer(args.recording, port=args.port, host=args.host)
    print(f"compacta view: {args.recording} at {server.url} (Ctrl-C stops)", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0
