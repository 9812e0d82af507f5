"""What the pytest files share: this tree's package on sys.path, the `slow` marker, the compacta launcher of
the build under test, and one small real compaction made once per session.

Tests marked `slow` (the campaign runs and the tests that kill a run and read what it left) are deselected by
default (pytest.ini); ctest runs them as the separate test `pytest_slow` (`python3 -m pytest -m slow`)."""
import os
import sys

import pytest

# The package of this tree (py/) when PYTHONPATH does not name one: the tests that need no compiled module
# (statistics, recordings, campaign tables) then run from a bare checkout too.
PY = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "py"))
if PY not in sys.path:
    sys.path.insert(0, PY)


@pytest.fixture(scope="session")
def launcher() -> str:
    """build/bin/compacta of the build under test (COMPACTA_BUILD, set by ctest); skips the test without it."""
    build = os.environ.get("COMPACTA_BUILD")
    path = os.path.join(build, "bin", "compacta") if build else None
    if not path or not os.path.exists(path):
        pytest.skip("the compacta launcher needs COMPACTA_BUILD (set by ctest)")
    return path


@pytest.fixture(scope="session")
def small_compaction(tmp_path_factory) -> str:
    """Path of a real small compaction (300 spheres to rho = 0.75, ~1 s CPU), made once per test session for
    the tests that read, draw, export or serve a recording."""
    compacta = pytest.importorskip("compacta")
    if compacta._compacta is None:
        pytest.skip("needs the compiled module _compacta")
    from compacta import cli
    path = tmp_path_factory.mktemp("small_compaction") / "compaction300.h5"
    assert cli.main(["compact", "--n", "300", "--diameter", "3.5e-3", "--radius", "220e-6", "--rho-max", "0.75",
                     "--out", str(path), "--quiet"]) == 0
    return os.fspath(path)
