"""`compacta render`: draw a recorded state as shaded spheres into a PNG; the --record / --step / --rho choice
of a recorded state."""
from __future__ import annotations

from .. import recording, validation
from ..progress import progress
from ..render import COLORINGS, render
from .options import recording_command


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


def add_parser(sub):
    p = recording_command(sub, "render",
                          help="draw a recorded state as shaded spheres into a PNG (no display needed)",
                          description="Ray-cast shaded spheres (orthographic, depth-buffered) coloured by a "
                                      "quantity; optionally cut open along the die axis and with the force "
                                      "network of the slice through the axis.")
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
