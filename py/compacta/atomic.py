"""Files replaced atomically: a temporary file in the same directory is written and then renamed over the
target, so a reader sees either the old content or the whole new one, never half a file. Used by the bed
files (bed_file.py) and the campaign directory (campaign/store.py)."""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def replacing(path, prefix: str, suffix: str):
    """Yields the path of a new temporary file next to `path` (named prefix...suffix) for the block to write;
    renames it over `path` when the block ends, and removes it when the block raises."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=prefix, suffix=suffix)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a shared cache or campaign must be readable
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_atomic(path, data: bytes | str) -> None:
    """Write a file so that readers see either the old content or the whole new one (flushed to disk)."""
    path = Path(path)
    with replacing(path, f".tmp-{path.name}.", ".part") as tmp:
        with open(tmp, "wb") as handle:
            handle.write(data.encode() if isinstance(data, str) else data)
            handle.flush()
            os.fsync(handle.fileno())
