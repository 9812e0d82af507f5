"""The part the text formats (extended XYZ, LAMMPS dump) share: one open file, and rows of columns written
with 17 significant digits for floats (a round trip is exact) and plain integers."""
from __future__ import annotations


class TextWriter:
    suffix = ""

    def __init__(self, path: str):
        self.path = path
        self._file = open(path, "w", encoding="ascii")  # noqa: SIM115 - closed by close()

    def write_rows(self, columns, prefix: str = ""):
        """One line per row of the equal-length columns (numpy arrays), each line starting with prefix."""
        row = prefix + " ".join("%d" if c.dtype.kind in "iu" else "%.17g" for c in columns) + "\n"
        # Python numbers (tolist) rather than a numpy scalar per cell: the same text, far fewer lookups.
        self._file.writelines(row % r for r in zip(*(c.tolist() for c in columns)))

    def close(self):
        self._file.close()
