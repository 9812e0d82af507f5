"""`compacta view`: serve a recording to the browser (compacta.viewer)."""
from __future__ import annotations

from .. import validation
from ..viewer import ViewerServer
from .options import recording_command


def add_parser(sub):
    p = recording_command(sub, "view", help="serve a recording to the browser: the bed in 3D, a record slider, curves",
                          description="Serves a page on localhost: the bed as instanced three.js spheres, a record "
                                      "slider, a colouring choice, the compaction curve and Z(rho). States are sent "
                                      "one at a time on request.")
    p.add_argument("--port", type=int, default=8765,
                   help="port on localhost, 0 to 65535 (default 8765; 0 picks a free one)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.set_defaults(func=_view)


def _view(args) -> int:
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
