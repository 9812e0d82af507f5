"""The browser viewer's HTTP server: the page, the bundled script, and one state at a time.

    compacta view run.h5 [--port 8765]        # then open http://localhost:8765/

Endpoints (all GET)::

  /                  the page (web/index.html)
  /viewer.js         the three.js bundle built by scripts/build_viewer.sh (no network at run time)
  /api/summary       JSON: N, records, steps, die radius, wall heights per record, the colourings, and the
                     curves rho, sigma_upper, sigma_lower, die_pressure, the bulk mean coordination Z and
                     the bulk particle count n_bulk (Z of fewer than min_bulk is marked on the page)
  /api/state?record=k
                     one record as little-endian float32, one block of N values per field of
                     summary["state_fields"] (x, y, z, radius, then one block per colouring; density is
                     the Laguerre cell's local density, NaN for a hidden sphere)
  /api/pores?record=k
                     the record's open pores as little-endian float32, four blocks of M values: the
                     centres x, y, z and the hole radii (compacta.stats.laguerre); the page draws those of
                     the cut face's slab as translucent spheres

The recording stays on the server; the page fetches a state when the slider moves. States are cached
(the last few), the curves computed once.
"""
from __future__ import annotations

import json
import os
import threading
from collections import OrderedDict
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from urllib.parse import parse_qs, urlparse

import numpy as np

from ..render import COLORINGS as RENDER_COLORINGS
from .. import recording
from ..render import colour_values

WEB = os.path.join(os.path.dirname(__file__), "web")
COLOURINGS = tuple(RENDER_COLORINGS)   # render's colourings, in its order
STATE_FIELDS = ("x", "y", "z", "radius") + COLOURINGS
CACHED_STATES = 8
MIN_BULK = 100       # compacta.stats.reliability.MIN_BULK, read there without importing scipy


def bundle_path() -> str | None:
    """The viewer bundle: $COMPACTA_VIEWER_BUNDLE, else <build>/viewer/viewer.js next to the source tree
    ($COMPACTA_BUILD or <repo>/build)."""
    env = os.environ.get("COMPACTA_VIEWER_BUNDLE")
    if env:
        return env if os.path.isfile(env) else None
    repo = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
    for build in (os.environ.get("COMPACTA_BUILD"), os.path.join(repo, "build")):
        if build and os.path.isfile(os.path.join(build, "viewer", "viewer.js")):
            return os.path.join(build, "viewer", "viewer.js")
    return None


class RecordingSource:
    """What the server serves from one recording; thread-safe (h5py reads are serialised)."""

    def __init__(self, path):
        self.rec = recording.open(path)
        for field in ("positions", "contacts", "walls", "punch"):
            if not self.rec.has(field):
                self.rec.close()
                raise recording.RecordingError(f"{path}: the viewer needs the '{field}' field "
                                               f"(recorded: {', '.join(self.rec.fields)})")
        if len(self.rec) == 0:
            self.rec.close()
            raise recording.RecordingError(f"{path}: the recording has no complete records")
        self._lock = threading.Lock()
        self._states: OrderedDict[int, bytes] = OrderedDict()
        self._pores: OrderedDict[int, bytes] = OrderedDict()
        self._last = (None, None)  # (record, State) last read: its Laguerre cells serve the state and its pores
        self._summary = None

    def close(self):
        self.rec.close()

    def summary(self) -> dict:
        with self._lock:
            if self._summary is None:
                rec = self.rec
                obs = rec.observables
                z_bulk, n_bulk, damaged = [], [], []
                for k in range(len(rec)):
                    try:
                        state = rec[k]
                        z, bulk = state.z_bulk, int(state.bulk.sum())
                    except ValueError:  # a damaged record (RecordingError): the page says so when it is chosen
                        damaged.append(k)
                        z, bulk = np.nan, 0
                    z_bulk.append(None if np.isnan(z) else z)
                    n_bulk.append(bulk)
                curves = {name: [float(v) for v in obs[name]] for name in
                          ("density", "sigma_upper", "sigma_lower", "die_pressure") if name in obs}
                curves["Z"] = z_bulk
                curves["n_bulk"] = n_bulk      # the page marks the Z of states below MIN_BULK (stats.reliability)
                self._summary = {
                    "path": os.path.basename(rec.path), "n": rec.n_particles, "records": len(rec),
                    "steps": [int(s) for s in rec.steps], "radius": float(rec.radii.mean()),
                    "die_radius": float(rec.parameters.get("die_radius", 0.0)),
                    "lower_z": [float(v) for v in obs["lower_punch_z"]],
                    "upper_z": [float(v) for v in obs["upper_punch_z"]],
                    "law": rec.parameters.get("law"), "m": rec.parameters.get("m"),
                    "colourings": list(COLOURINGS), "state_fields": list(STATE_FIELDS), "curves": curves,
                    "damaged_records": damaged, "min_bulk": MIN_BULK}
            return self._summary

    def state(self, k: int) -> bytes:
        with self._lock:
            k = self.rec._index(k)
            if k in self._states:
                self._states.move_to_end(k)
                return self._states[k]
            s = self._state_of(k)
            blocks = [s.positions[:, 0], s.positions[:, 1], s.positions[:, 2], s.radii]
            blocks += [colour_values(s, name) for name in COLOURINGS]
            data = np.concatenate([np.asarray(b, "<f4") for b in blocks]).tobytes()
            return self._cache(self._states, k, data)

    def pores(self, k: int) -> bytes:
        """The open pores of record k (compacta.stats.laguerre: the largest sphere about each orthocentre of the
        weighted Delaunay tetrahedra that overlaps none of its four particles) as float32 blocks x, y, z [m] of
        the centres and the hole radii [m]."""
        with self._lock:
            k = self.rec._index(k)
            if k in self._pores:
                self._pores.move_to_end(k)
                return self._pores[k]
            cells = self._state_of(k).laguerre
            centre = np.asarray(cells.pore_hole_centre, float).reshape(-1, 3)
            blocks = [centre[:, 0], centre[:, 1], centre[:, 2], cells.pore_hole]
            data = np.concatenate([np.asarray(b, "<f4") for b in blocks]).tobytes()
            return self._cache(self._pores, k, data)

    def _state_of(self, k: int):
        """The State of record k (under the lock), kept until another record is read."""
        if self._last[0] != k:
            self._last = (k, self.rec[k])
        return self._last[1]

    @staticmethod
    def _cache(cache, k, data):
        cache[k] = data
        while len(cache) > CACHED_STATES:
            cache.popitem(last=False)
        return data


LOCAL_NAMES = ("localhost", "127.0.0.1", "::1")
SOCKET_TIMEOUT = 30.0  # seconds a connection may stay silent: a half-open one must not hold its thread for ever


def host_name(header: str) -> str:
    """The name of a Host header, without its port ('[::1]:8765' -> '::1')."""
    header = header.strip().lower()
    if header.startswith("["):
        return header[1:].split("]", 1)[0]
    return header.rsplit(":", 1)[0] if header.count(":") == 1 else header


def make_handler(source: RecordingSource, bundle: str, allowed_hosts=LOCAL_NAMES):
    class Handler(BaseHTTPRequestHandler):
        timeout = SOCKET_TIMEOUT

        def log_message(self, *args):      # quiet: the page polls nothing, but keep the terminal clean
            pass

        def _send(self, body: bytes, content_type: str, status=HTTPStatus.OK):
            self.send_response(status)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def _error(self, status, message):
            self._send(json.dumps({"error": message}).encode(), "application/json", status)

        def do_GET(self):  # noqa: N802 - the http.server API
            url = urlparse(self.path)
            # A page on another site can reach this server through a DNS name that resolves to 127.0.0.1 (DNS
            # rebinding); its requests carry that name in Host. Only this machine's own names are served, as
            # Jupyter does.
            host = host_name(self.headers.get("Host", ""))
            if host not in allowed_hosts:
                return self._error(HTTPStatus.FORBIDDEN, f"Host {host!r} is not this viewer's "
                                                         f"(it answers {', '.join(allowed_hosts)})")
            try:
                if url.path in ("/", "/index.html"):
                    with open(os.path.join(WEB, "index.html"), "rb") as f:
                        self._send(f.read(), "text/html; charset=utf-8")
                elif url.path == "/viewer.js":
                    with open(bundle, "rb") as f:
                        self._send(f.read(), "text/javascript; charset=utf-8")
                elif url.path == "/api/summary":
                    self._send(json.dumps(source.summary()).encode(), "application/json")
                elif url.path in ("/api/state", "/api/pores"):
                    query = parse_qs(url.query)
                    if "record" not in query:
                        return self._error(HTTPStatus.BAD_REQUEST, "give ?record=k")
                    try:
                        k = int(query["record"][0])
                    except ValueError:
                        return self._error(HTTPStatus.BAD_REQUEST, "record must be an integer")
                    try:
                        data = source.state(k) if url.path == "/api/state" else source.pores(k)
                    except IndexError as err:
                        return self._error(HTTPStatus.NOT_FOUND, str(err))
                    except ValueError as err:  # RecordingError: a damaged record
                        return self._error(HTTPStatus.UNPROCESSABLE_ENTITY, str(err))
                    self._send(data, "application/octet-stream")
                elif url.path == "/favicon.ico":
                    self._send(b"", "image/x-icon", HTTPStatus.NO_CONTENT)
                else:
                    self._error(HTTPStatus.NOT_FOUND, f"no such page: {url.path}")
            except (BrokenPipeError, ConnectionResetError):
                pass
    return Handler


class ViewerServer:
    """A running viewer: ViewerServer(path, port=0).start() serves in a thread; .url, .stop()."""

    def __init__(self, path, port: int = 8765, host: str = "127.0.0.1"):
        bundle = bundle_path()
        if bundle is None:
            raise FileNotFoundError("the viewer's script bundle is not built: run scripts/build_viewer.sh "
                                    "(npm install + esbuild into build/viewer/viewer.js; scripts/setup.sh does it)")
        self.source = RecordingSource(path)
        allowed = LOCAL_NAMES if host in ("", "0.0.0.0", "::") else tuple(dict.fromkeys((*LOCAL_NAMES, host.lower())))
        try:
            self.httpd = ThreadingHTTPServer((host, port), make_handler(self.source, bundle, allowed))
        except OSError as err:
            self.source.close()
            raise OSError(f"--host {host} --port {port}: cannot listen there ({err.strerror or err})") from None
        self.httpd.daemon_threads = True
        self._thread = None

    @property
    def url(self) -> str:
        host, port = self.httpd.server_address[:2]
        return f"http://{'localhost' if host in ('127.0.0.1', '') else host}:{port}/"

    def start(self) -> "ViewerServer":
        self._thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self._thread.start()
        return self

    def serve_forever(self):
        self.httpd.serve_forever()

    def stop(self):
        self.httpd.shutdown()
        self.httpd.server_close()
        self.source.close()
