"""A run's identity: hashes of its complete settings and of the versions that decide its result.

Two hashes, both SHA-256 of canonical JSON (sorted keys, no spaces, floats as Python's shortest repr) of the
RunSpec with every default filled in:

- the compaction hash: bed, law and compaction settings, with compacta's version, the recording format
  version and the deposition algorithm version. It names the run's files (the recording is the expensive
  part), so a run whose analysis settings change keeps its recording and is only analysed again;
- the run hash: everything, the analysis settings and the analysis schema version included. A run is done
  when its analysis carries this hash.

So a run is recomputed exactly when something that can change its numbers changed: a setting in the table,
a default in the code, or one of those versions.
"""
from __future__ import annotations

import hashlib
import json

from ..version import __version__
from ..packing import ALGORITHM_VERSION
from ..recording import FORMAT_VERSION

HASH_LENGTH = 12
COMPACTION_VERSIONS = ("compacta", "recording_format", "bed_algorithm")


def versions() -> dict:
    from ..stats.schema import SCHEMA_VERSION  # heavy: compacta.stats imports scipy
    return {"compacta": __version__, "analysis_schema": SCHEMA_VERSION, "recording_format": FORMAT_VERSION,
            "bed_algorithm": ALGORITHM_VERSION}


def canonical_json(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _digest(payload) -> str:
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()


def run_hash(spec, version_info: dict | None = None) -> str:
    payload = {"run": spec.to_json(), "versions": versions() if version_info is None else version_info}
    return _digest(payload)


def compaction_hash(spec, version_info: dict | None = None) -> str:
    version_info = versions() if version_info is None else version_info
    run = spec.to_json()
    payload = {"compaction": {k: run[k] for k in ("bed", "law", "compaction")},
               "versions": {k: version_info[k] for k in COMPACTION_VERSIONS}}
    return _digest(payload)


def run_name(spec, digest: str | None = None) -> str:
    """File stem of a run: readable bed, m and seed, then its compaction hash."""
    digest = digest or compaction_hash(spec)
    return f"{spec.bed['name']}-m{spec.m:g}-seed{spec.bed['seed']}-{digest[:HASH_LENGTH]}"
