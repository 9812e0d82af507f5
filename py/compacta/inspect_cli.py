"""compacta export / render / view: look at a recording in ParaView, as a picture, or in the browser."""
from __future__ import annotations


def add_parsers(sub):
    p = sub.add_parser("export", help="write a recording as VTK files (ParaView) with one .pvd time series",
                       description="Per recorded step: the particles (radius, contacts, summed overlap, force sum, "
                                   "net force, q6, local density, cell volume, bulk and rattler flags), the contact network as lines (force, "
                                   "contact radius) and the walls as surfaces; RUN.pvd opens them as a time series.")
    p.add_argument("recording", help="RUN.h5 written by compacta compact or an Hdf5Recorder")
    p.add_argument("--vtk", metavar="DIR", required=True, help="directory for the .vtp files and the .pvd")
    p.add_argument("--records", default="all", help="'all' (default), a:b[:c], or a comma list of record indices")
    p.add_argument("--no-order", action="store_true", help="leave out the q6 order field (saves its cost)")
    p.add_argument("--no-cells", action="store_true",
                   help="leave out the Laguerre-cell fields local_density and cell_volume (saves their cost)")
    p.set_defaults(func=_export)
    add_render_parser(sub)
    add_view_parser(sub)


def _export(args) -> int:
    from . import export_vtk, recording, validation
    validation.output_folder(args.vtk, "--vtk")
    with recording.open(args.recording) as rec:
        try:
            records = export_vtk.parse_records(args.records, len(rec))
        except ValueError as err:
            if "invalid literal" not in str(err):
                raise
            raise ValueError(f"--records {args.records!r}: give 'all', a:b[:c] or a comma list of record indices "
                             f"(integers)") from None
        pvd = export_vtk.export(rec, args.vtk, records=records, order=not args.no_order, cells=not args.no_cells)
    print(f"wrote {len(records)} records ({3 * len(records)} .vtp files) and {pvd}")
    return 0


def add_state_choice(p):
    """--record / --step / --rho: which recorded state a command looks at (default the last)."""
    which = p.add_mutually_exclusive_group()
    which.add_argument("--record", type=int, default=None, help="record index (negative from the end; default -1)")
    which.add_argument("--step", type=int, default=None, help="the recorded scene step")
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
                   help="draw the contacts of the slice |y| < R as lines whose width follows the force")
    p.add_argument("--width", type=int, default=1200, help="image width of the bed in pixels (default 1200)")
    p.add_argument("--elevation", type=float, default=None,
                   help="camera elevation in degrees (default 20, or 0 with --cut / --force-network)")
    p.set_defaults(func=_render)


MAX_RENDER_WIDTH = 20_000  # pixels: the ray caster holds a few arrays of width x height doubles


def _render(args) -> int:
    from . import recording, validation
    from .render import render
    validation.output_path(args.out, "--out", inputs=[args.recording])
    if not args.out.lower().endswith(".png"):
        raise ValueError(f"--out {args.out}: give a file name ending in .png (the image is a PNG)")
    validation.integer("--width", args.width, 16, MAX_RENDER_WIDTH)
    if args.elevation is not None:
        validation.finite("--elevation", args.elevation, -90.0, 90.0, low_open=False, high_open=False)
    with recording.open(args.recording) as rec:
        state = chosen_state(rec, args)
        info = render(state, args.out, color=args.color, cut=args.cut, force_network=args.force_network,
                      width=args.width, elevation=args.elevation)
    print(f"wrote {args.out}: {info['width']} x {info['height']} px bed, {info['visible']} spheres visible"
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
