"""Progress and time left for long commands (analyze, export, render): a tqdm bar on stderr, so stdout keeps
only the results; none with --quiet, when stderr is not a terminal (a log or a pipe would keep every redraw,
and an error must stay the one line on stderr) or when tqdm is missing."""
from __future__ import annotations

import contextlib
import sys


class Progress:
    """A callable(done, total) that moves a tqdm bar to `done` of `total` units."""

    def __init__(self, desc: str, unit: str, quiet: bool = False, stream=None, mininterval: float = 0.1):
        self._bar = None
        self._mininterval = mininterval
        self._desc, self._unit, self._stream = desc, unit, stream or sys.stderr
        isatty = getattr(self._stream, "isatty", None)
        self._quiet = quiet or not (isatty and isatty())   # a bar only on a terminal: a log keeps one-line errors

    def __call__(self, done: int, total: int):
        if self._quiet:
            return
        if self._bar is None:
            try:
                from tqdm import tqdm
            except ImportError:
                self._quiet = True
                return
            self._bar = tqdm(total=total, desc=self._desc, unit=self._unit, file=self._stream, dynamic_ncols=True,
                             leave=False, mininterval=self._mininterval)
        self._bar.total = total
        self._bar.update(done - self._bar.n)

    def close(self):
        if self._bar is not None:
            self._bar.close()
            self._bar = None


@contextlib.contextmanager
def progress(desc: str, unit: str, quiet: bool = False):
    """with progress("export", "record", args.quiet) as tick: ... tick(done, total)"""
    bar = Progress(desc, unit, quiet)
    try:
        yield bar
    finally:
        bar.close()
