"""A real small compaction (300 spheres to rho = 0.75, ~1 s CPU) shared by the inspection tests."""
import os

import pytest


def small_compaction(tmp_path_factory) -> str:
    """Path of the recording, made once per test session."""
    compacta = pytest.importorskip("compacta")
    if compacta._compacta is None:
        pytest.skip("needs the compiled module _compacta")
    path = tmp_path_factory.getbasetemp() / "compaction300.h5"
    if not path.exists():
        from compacta import cli
        assert cli.main(["compact", "--n", "300", "--diameter", "3.5e-3", "--radius", "220e-6", "--rho-max", "0.75",
                         "--out", str(path), "--quiet"]) == 0
    return os.fspath(path)
