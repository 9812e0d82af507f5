"""The compiled engine `_compacta` (pybind11, built into build/python), loaded here once for the package.

The statistics, the recording reader and the command line's parser work without it; what needs it takes it
from `require_engine()`, which says how to build it when it is missing."""
try:
    import _compacta
except ImportError as _err:  # statistics and the recording reader work without it
    _compacta = None
    _import_error = _err
else:
    _import_error = None


def require_engine():
    """The compiled module; a clear ImportError when it is missing."""
    if _compacta is None:
        raise ImportError(f"compacta's compiled module _compacta is not importable ({_import_error}); build it "
                          "with cmake and put build/python on PYTHONPATH (build/bin/compacta does this)")
    return _compacta


def engine_default(read):
    """read(_compacta): a default written in the compiled module; None without it, whose absence the
    command reports when it runs."""
    if _compacta is None:
        return None
    return read(_compacta)
