"""Ballistic deposition from Python: the API, the bed cache and file format, the measures, the CLI."""
import math
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

from compacta import packing, presets
from compacta.bed import Bed

R = 220e-6
SMALL = dict(n=400, die_diameter=16 * R, radius=R)  # about 0.05 s to deposit


@pytest.fixture(scope="module")
def small_bed():
    return packing.deposit(**SMALL, seed=3)


def test_small_bed_is_sound(small_bed):
    b = small_bed
    assert b.n == 400 and b.method == "ballistic" and b.seed == 3
    geometry = packing.check_geometry(b)
    assert geometry["max_overlap"] <= 1e-9
    assert geometry["max_die_excess"] <= 1e-9
    assert geometry["max_floor_excess"] <= 1e-9
    supports = packing.check_supports(b)
    assert supports["floating"] == []
    assert supports["on_floor"] + supports["held"] == b.n
    assert b.info["redraws"] == 0
    # The reported supports agree: floor-resting spheres say floor, the others name three supports.
    count = b.info["support_count"]
    on_floor = b.positions[:, 2] - R <= 1e-9 * R
    assert np.all(b.info["supports"][on_floor, 0] == packing.SUPPORT_FLOOR)
    assert np.all(count[~on_floor] == 3)


def test_same_seed_same_bed_and_different_seed_different_bed(small_bed):
    again = packing.deposit(**SMALL, seed=3)
    assert np.array_equal(again.positions, small_bed.positions)
    other = packing.deposit(**SMALL, seed=4)
    assert not np.any(np.all(other.positions == small_bed.positions, axis=1))


@pytest.mark.parametrize("kwargs, words", [
    (dict(n=0), "n (number of spheres)"),
    (dict(n=-3), "n (number of spheres)"),
    (dict(n=2.5), "integer"),
    (dict(radius=-R), "radius"),
    (dict(radius=0.0), "radius"),
    (dict(die_diameter=-1e-3), "die_diameter"),
    (dict(die_diameter=float("nan")), "die_diameter"),
    (dict(radius=8 * R), "smaller than die_diameter/2"),
    (dict(seed=-1), "seed"),
])
def test_bad_parameters_raise_a_clear_value_error(kwargs, words):
    params = dict(SMALL, **kwargs)
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        packing.deposit(**params)


def test_bulk_solid_fraction_and_global_density(small_bed):
    b = small_bed
    bulk = packing.bulk_solid_fraction(b)
    glob = packing.global_relative_density(b)
    assert 0.54 < bulk < 0.62       # rolling deposition: about 0.58
    assert glob < bulk               # the wall layer and the rough top are looser
    assert glob == pytest.approx(b.n * 4 / 3 * math.pi * R**3 / (math.pi * (b.die_diameter / 2) ** 2 * b.top))


def test_solid_volume_quadrature_is_exact():
    big = 10 * R
    v = 4 / 3 * math.pi * R**3
    # Inside; half below a plane; a sphere on the axis cut by a thinner cylinder (closed form).
    assert packing.solid_volume_in_cylinder([[0, 0, 5 * R]], R, big, 0, 10 * R) == pytest.approx(v, rel=1e-12)
    assert packing.solid_volume_in_cylinder([[0, 0, 5 * R]], R, big, 5 * R, 10 * R) == pytest.approx(v / 2, rel=1e-12)
    a = 0.6 * R
    exact = 4 * math.pi / 3 * (R**3 - (R**2 - a**2) ** 1.5)
    assert packing.solid_volume_in_cylinder([[0, 0, 5 * R]], R, a, 0, 10 * R) == pytest.approx(exact, rel=1e-9)
    # A sphere centred on a very large cylinder's surface: half inside.
    huge = 1e4 * R
    assert packing.solid_volume_in_cylinder([[huge, 0, 5 * R]], R, huge, 0, 10 * R) == pytest.approx(v / 2, rel=1e-4)


def test_solid_volume_matches_monte_carlo():
    rng = np.random.default_rng(5)
    centres = np.array([[3.4 * R, 0.5 * R, 1.3 * R], [-2.9 * R, 1.1 * R, 3.7 * R]])
    cyl, lo, hi = 3.8 * R, 1.0 * R, 3.5 * R
    quad = packing.solid_volume_in_cylinder(centres, R, cyl, lo, hi)
    pts = rng.uniform(-R, R, size=(400_000, 3))
    pts = pts[np.sum(pts**2, axis=1) <= R * R]
    inside = 0.0
    for c in centres:
        q = pts + c
        inside += np.mean((np.hypot(q[:, 0], q[:, 1]) <= cyl) & (q[:, 2] >= lo) & (q[:, 2] <= hi))
    assert quad == pytest.approx(inside * 4 / 3 * math.pi * R**3, rel=5e-3)


def test_coordination_counts_pairs_floor_and_wall():
    rd = 5 * R
    positions = [[0, 0, R], [2 * R, 0, R], [rd - R, 0, 4 * R]]  # a touching pair on the floor; one at the wall
    b = Bed(np.array(positions), R, 2 * rd)
    c = packing.coordination(b)
    assert c["pairs"] == 1 and c["floor_contacts"] == 2 and c["wall_contacts"] == 1
    assert c["z_mean"] == pytest.approx(2 / 3)


def test_bed_file_round_trip(tmp_path, small_bed):
    path = tmp_path / "bed.h5"
    presets.bed_file_save(small_bed, path)
    back = presets.bed_file_load(path)
    assert np.array_equal(back.positions, small_bed.positions)
    assert (back.radius, back.die_diameter, back.seed, back.method) == (R, SMALL["die_diameter"], 3, "ballistic")
    assert np.array_equal(back.info["supports"], small_bed.info["supports"])
    with h5py.File(path, "r") as f:
        assert f["compacta"].attrs["format"] == "compacta-bed"
        assert f["compacta"].attrs["format_version"] == 1
        assert f["positions"].attrs["unit"] == "m"
    assert not list(tmp_path.glob("*.tmp"))  # the temporary file was renamed away


def test_foreign_and_damaged_files_raise_bed_file_error(tmp_path, small_bed):
    with pytest.raises(presets.BedFileError, match="no such file"):
        presets.bed_file_load(tmp_path / "missing.h5")
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5")
    with pytest.raises(presets.BedFileError, match="not an HDF5 file"):
        presets.bed_file_load(text)
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["positions"] = np.zeros((2, 3))
    with pytest.raises(presets.BedFileError, match="not a compacta bed"):
        presets.bed_file_load(foreign)
    future = tmp_path / "future.h5"
    presets.bed_file_save(small_bed, future)
    with h5py.File(future, "a") as f:
        f["compacta"].attrs["format_version"] = 99
    with pytest.raises(presets.BedFileError, match="version 99"):
        presets.bed_file_load(future)
    broken = tmp_path / "broken.h5"
    presets.bed_file_save(small_bed, broken)
    with h5py.File(broken, "a") as f:
        del f["positions"]
        f["positions"] = np.zeros((5, 2))
    with pytest.raises(presets.BedFileError, match="shape"):
        presets.bed_file_load(broken)
    assert issubclass(presets.BedFileError, ValueError)


def test_cache_builds_once_then_loads_and_repairs_damage(tmp_path):
    first = presets.cached_deposit(**SMALL, seed=2, cache_dir=tmp_path)
    assert first.info["cache"] == "built"
    files = list(tmp_path.glob("*.h5"))
    assert len(files) == 1 and "seed2" in files[0].name
    second = presets.cached_deposit(**SMALL, seed=2, cache_dir=tmp_path)
    assert second.info["cache"] == "loaded"
    assert np.array_equal(first.positions, second.positions)
    other = presets.cached_deposit(**SMALL, seed=5, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("*.h5"))) == 2 and not np.array_equal(other.positions, first.positions)
    files[0].write_bytes(b"garbage")  # a damaged entry is rebuilt, not trusted
    third = presets.cached_deposit(**SMALL, seed=2, cache_dir=tmp_path)
    assert third.info["cache"] == "built" and np.array_equal(third.positions, first.positions)


def test_presets_match_the_study():
    assert presets.PRESETS["6k"] == dict(n=6512, die_diameter=10e-3, radius=220e-6)
    assert presets.PRESETS["20k"] == dict(n=22180, die_diameter=15e-3, radius=220e-6)
    assert presets.PRESETS["40k"] == dict(n=39914, die_diameter=10e-3, radius=125e-6)
    with pytest.raises(ValueError, match="unknown bed preset"):
        presets.bed("7k")


def test_cache_dir_from_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("COMPACTA_CACHE", str(tmp_path / "env-cache"))
    assert presets.cache_path(**SMALL, seed=1).parent == tmp_path / "env-cache"


def _run(command, tmp_path):
    env = dict(os.environ, COMPACTA_CACHE=str(tmp_path / "cache"))
    return subprocess.run(command, capture_output=True, text=True, env=env, timeout=120)


def test_deposit_module_cli(tmp_path):
    out = tmp_path / "bed.h5"
    result = _run([sys.executable, "-m", "compacta.cli.deposit", "--n", "300", "--diameter", repr(16 * R),
                   "--radius", "220um", "--seed", "2", "--out", str(out)], tmp_path)
    assert result.returncode == 0, result.stderr
    assert "N = 300" in result.stdout and "bulk" in result.stdout and "coordination" in result.stdout
    assert presets.bed_file_load(out).n == 300


def test_compacta_deposit_command(tmp_path, launcher):
    tool = launcher
    out = tmp_path / "bed.h5"
    result = _run([tool, "deposit", "--n", "300", "--diameter", "3.52mm", "--radius", "220um", "--seed", "1",
                   "--out", str(out)], tmp_path)
    assert result.returncode == 0, result.stderr
    for words in ("N = 300", "bed height", "global", "bulk", "coordination", "time"):
        assert words in result.stdout
    bed = presets.bed_file_load(out)
    assert bed.n == 300 and bed.seed == 1
    bad = _run([tool, "deposit", "--n", "10", "--diameter", "1mm", "--radius", "1mm"], tmp_path)
    assert bad.returncode != 0 and "die_diameter/2" in bad.stderr
    both = _run([tool, "deposit", "--preset", "6k", "--n", "10"], tmp_path)
    assert both.returncode != 0 and "either --preset" in both.stderr


def test_bed_from_spec_reads_n_colon_d_and_names_bad_specs(tmp_path):
    b = presets.bed_from_spec("40:2.5e-3", radius=220e-6, seed=2, cache_dir=tmp_path)
    assert (b.n, b.die_diameter, b.radius, b.seed) == (40, 2.5e-3, 220e-6, 2)
    assert presets.bed_from_spec("40:2.5e-3", radius=220e-6, seed=2, cache_dir=tmp_path).info["cache"] == "loaded"
    for bad in ("6 k", "40:", "forty:2e-3"):
        with pytest.raises(ValueError, match="preset .* or N:D"):
            presets.bed_from_spec(bad, cache_dir=tmp_path)
