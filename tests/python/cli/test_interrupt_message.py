"""An interrupted compaction says how to go on: the one-line message names `compacta resume` and the file."""
import os
import signal
import subprocess

import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)


def test_interrupt_names_compacta_resume(tmp_path, launcher):
    out = tmp_path / "run.h5"
    proc = subprocess.Popen([launcher, "compact", "--n", "300", "--diameter", "3.5e-3", "--radius", "220e-6",
                             "--rho-max", "0.9", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    for line in proc.stdout:
        if line.strip().startswith("3 "):          # a few steps are recorded
            break
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGINT, err
    assert err.strip() == (f"compacta compact: interrupted by SIGINT: the recording {out} keeps every completed "
                           f"step; continue it with `compacta resume {out}`")
    with compacta.open(out) as rec:
        assert len(rec) >= 4
