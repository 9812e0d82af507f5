"""What every command's failure report shares: the debug switch and a scene script's error."""
from __future__ import annotations

import os
import traceback

DEBUG_VARIABLE = "COMPACTA_DEBUG"  # set (non-empty): a failure of any command raises with its full traceback


class ScriptError(Exception):
    """An error raised inside a scene script: reported as one line with the script's line number (the
    deepest frame in the script; a SyntaxError's own line)."""

    def __init__(self, script, error):
        frames = [f for f in traceback.extract_tb(error.__traceback__)
                  if os.path.abspath(f.filename) == os.path.abspath(script)]
        line = frames[-1].lineno if frames else None
        if isinstance(error, SyntaxError) and error.lineno and error.filename \
                and os.path.abspath(error.filename) == os.path.abspath(script):
            line = error.lineno
        where = f"{script}:{line}" if line else script
        text = error.msg if isinstance(error, SyntaxError) and error.msg else str(error)
        first = text.splitlines()[0] if text else ""
        super().__init__(f"{where}: {type(error).__name__}: {first}" if first else f"{where}: {type(error).__name__}")
        self.error = error
