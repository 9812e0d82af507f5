"""Shared pieces of the campaign tests: a tiny table (200 spheres to rho 0.70, ~1 s per compaction, one
analysed state), the environment for subprocesses, and a summary stripped of what legitimately differs between
two executions of the same runs (timings, hosts)."""
import os
import subprocess

import _compacta
import compacta

PYTHON = "/usr/bin/python3"


def tiny_table(m_values, *, failing_m=None, n=200, die_diameter=3.2e-3, rho_max=0.70, name="tiny") -> str:
    m_list = ", ".join(f"{m:g}" for m in m_values)
    text = f"""
[campaign]
name = "{name}"
beds = ["tiny"]
m = [{m_list}]

[bed.tiny]
n = {n}
die_diameter = {die_diameter}
radius = 220e-6

[compaction]
rho_max = {rho_max}

[analysis]
auto_states = 1
"""
    if failing_m is not None:
        text += f"""
[[run]]
bed = "tiny"
m = {failing_m:g}
compaction = {{ max_iterations = 1 }}
"""
    return text


def environment(tmp_path) -> dict:
    """What a subprocess needs to import compacta (this test run's tree) with single-threaded BLAS, and a
    private bed cache."""
    paths = [os.path.dirname(_compacta.__file__), os.path.dirname(os.path.dirname(compacta.__file__))]
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(paths + [env.get("PYTHONPATH", "")])
    env["COMPACTA_CACHE"] = str(tmp_path / "beds")
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[name] = "1"
    return env


def compacta_cli(args, env, timeout=180, **kwargs):
    return subprocess.run([PYTHON, "-m", "compacta", *args], env=env, capture_output=True, text=True,
                          timeout=timeout, **kwargs)


def comparable(summary: dict) -> dict:
    """The summary without per-run timing and host, and without the structure statistics (compared by
    assert_close_tree): what must agree exactly between two executions."""
    out = {k: v for k, v in summary.items() if k != "structure"}
    out["runs"] = [{k: v for k, v in row.items() if k != "timing"} for row in summary["runs"]]
    return out


def assert_close_tree(a, b, rel=1e-12, where="structure"):
    """Equal structure, numbers equal to `rel`. The structure statistics of one recording analysed in two
    processes differ in the last bit (seen: q4bar_mean 0.09762936561456335 against ...333), so they are
    compared to round-off, not bit for bit."""
    if isinstance(a, dict) and isinstance(b, dict):
        assert set(a) == set(b), f"{where}: keys differ: {sorted(set(a) ^ set(b))}"
        for key in a:
            assert_close_tree(a[key], b[key], rel, f"{where}.{key}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), f"{where}: lengths {len(a)} and {len(b)}"
        for k, (x, y) in enumerate(zip(a, b)):
            assert_close_tree(x, y, rel, f"{where}[{k}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert abs(a - b) <= rel * max(abs(a), abs(b)), f"{where}: {a!r} != {b!r}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


