"""A run's identity: a hash of its complete settings and of the versions that decide its result.

The hash covers the canonical JSON (sorted keys, no spaces, floats as Python's shortest repr) of the
RunSpec with every default filled in, plus compacta's version, the analysis schema version, the recording
format version and the deposition algorithm version. So a run is recomputed exactly when something that
can change its numbers changed: a setting in the table, a default in the code, or one of those versions.
"""
from __future__ import annotations

import hashlib
import json

HASH_LENGTH = 12


def versions() -> dict:
    from .. import __version__
    from ..packing import ALGORITHM_VERSION
    from ..recording import FORMAT_VERSION
    from ..stats.schema import SCHEMA_VERSION
    return {"compacta": __version__, "analysis_schema": SCHEMA_VERSION, "recording_format": FORMAT_VERSION,
            "bed_algorithm": ALGORITHM_VERSION}


def canonical_json(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_hash(spec, version_info: dict | None = None) -> str:
    payload = {"run": spec.to_json(), "versions": versions() if version_info is None else version_info}
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()


def run_name(spec, digest: str | None = None) -> str:
    """File stem of a run: readable bed, m and seed, then the hash that makes it unique."""
    digest = digest or run_hash(spec)
    return f"{spec.bed['name']}-m{spec.m:g}-seed{spec.bed['seed']}-{digest[:HASH_LENGTH]}"
