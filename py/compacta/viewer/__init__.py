"""The browser viewer: `compacta view run.h5` serves the bed in 3D (three.js, instanced spheres), a record
slider, a colouring choice and the compaction curves on localhost. server.py documents the endpoints;
web/ holds the page and its script, bundled by scripts/build_viewer.sh."""
from .server import ViewerServer, bundle_path

__all__ = ["ViewerServer", "bundle_path"]
