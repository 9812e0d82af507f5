"""Polydisperse ballistic deposition: radii drawn from a seeded distribution, the rolling geometry with
contact distances R_i + R_j, the bed file and cache, and the monodisperse deposit left bit for bit as it was."""
import hashlib
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy import stats

import compacta as cp
from compacta import packing, presets
from compacta.bed import Bed

R = 220e-6
DATA = Path(__file__).parent / "data"


def test_zero_spread_is_the_monodisperse_deposit_bit_for_bit():
    # Positions of two monodisperse deposits as written by the code before it drew radii.
    reference = np.load(DATA / "monodisperse_deposit_positions.npz")
    for key, (n, d, seed) in {"n400_D3p2mm_seed5": (400, 3.2e-3, 5), "n150_D1p1mm_seed3": (150, 1.1e-3, 3)}.items():
        for kwargs in ({}, dict(radius_spread=0.0), dict(radius_spread=0.0, radius_distribution="normal")):
            bed = packing.deposit(n, d, R, seed=seed, **kwargs)
            assert np.array_equal(bed.positions, reference[key]), (key, kwargs)
            assert not bed.polydisperse and np.all(bed.radii == R)
            assert "radius_spread" not in bed.info


@pytest.fixture(scope="module", params=[("uniform", 0.05), ("normal", 0.05), ("uniform", 0.12)])
def poly_bed(request):
    distribution, spread = request.param
    return packing.deposit(1200, 20 * R, R, seed=7, radius_spread=spread, radius_distribution=distribution)


def test_polydisperse_bed_has_no_overlap_and_every_sphere_rests(poly_bed):
    b = poly_bed
    assert b.polydisperse and b.radii.shape == (b.n,)
    # Brute force over all pairs, independent of the deposition's and the measures' neighbour search.
    p, r = b.positions, b.radii
    gap = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2) - (r[:, None] + r[None, :])
    np.fill_diagonal(gap, np.inf)
    assert gap.min() >= -1e-9 * R
    assert np.all(p[:, 2] - r >= -1e-9 * R)
    assert np.all(b.die_diameter / 2 - r - np.hypot(p[:, 0], p[:, 1]) >= -1e-9 * R)
    geometry = packing.check_geometry(b)
    assert max(geometry.values()) <= 1e-9
    held = packing.check_supports(b)
    assert held["floating"] == []
    assert held["on_floor"] + held["held"] == b.n
    # The reported supports are touched at R_i + R_j (sphere), R_i (floor), R_D - R_i (wall).
    for i in range(b.n):
        for s in b.info["supports"][i, :b.info["support_count"][i]]:
            if s >= 0:
                assert abs(np.linalg.norm(p[i] - p[s]) - (r[i] + r[s])) <= 1e-9 * R
                assert s < i
            elif s == packing.SUPPORT_FLOOR:
                assert abs(p[i, 2] - r[i]) <= 1e-9 * R
            else:
                assert abs(np.hypot(p[i, 0], p[i, 1]) - (b.die_diameter / 2 - r[i])) <= 1e-9 * R
    assert b.info["redraws"] == 0


def test_scene_die_takes_each_sphere_radius(poly_bed):
    scene = cp.Scene.die(poly_bed, cp.StorakersPlastic(kappa=245e9, m=1))
    assert np.array_equal(scene.radii, poly_bed.radii)
    assert math.isclose(poly_bed.top, float(np.max(poly_bed.positions[:, 2] + poly_bed.radii)))
    solid = 4 / 3 * np.pi * np.sum(poly_bed.radii ** 3)
    assert math.isclose(poly_bed.relative_density(), solid / (np.pi * (poly_bed.die_diameter / 2) ** 2 * poly_bed.top))


@pytest.mark.parametrize("distribution, spread", [("uniform", 0.03), ("normal", 0.05)])
def test_radius_sample_matches_the_distribution(distribution, spread):
    n = 3000
    b = packing.deposit(n, 30 * R, R, seed=11, radius_spread=spread, radius_distribution=distribution)
    x = b.radii / R
    # Mean 1 and standard deviation / mean = spread, within 4 standard errors of each (the normal's standard
    # error of a standard deviation, larger than the uniform's and the truncated normal's).
    assert abs(x.mean() - 1) < 4 * spread / math.sqrt(n)
    assert abs(x.std(ddof=1) / x.mean() - spread) < 4 * spread / math.sqrt(2 * (n - 1))
    if distribution == "uniform":
        half = spread * math.sqrt(3)
        assert x.min() >= 1 - half and x.max() <= 1 + half
        reference = stats.uniform(loc=1 - half, scale=2 * half)
    else:
        sigma = spread / stats.truncnorm(-3, 3).std()
        assert np.all(np.abs(x - 1) <= 3 * sigma)
        reference = stats.truncnorm(-3, 3, loc=1, scale=sigma)
    assert stats.kstest(x, reference.cdf).pvalue > 1e-3
    # The radii are drawn before any drop: they do not depend on where the spheres land.
    fewer = packing.deposit(100, 30 * R, R, seed=11, radius_spread=spread, radius_distribution=distribution)
    assert np.array_equal(fewer.radii, b.radii[:100])


def test_same_seed_same_bed_and_different_seed_different_bed():
    kwargs = dict(radius_spread=0.04, radius_distribution="normal")
    a = packing.deposit(300, 12 * R, R, seed=2, **kwargs)
    b = packing.deposit(300, 12 * R, R, seed=2, **kwargs)
    c = packing.deposit(300, 12 * R, R, seed=3, **kwargs)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.radii, b.radii)
    assert not np.any(a.radii == c.radii)
    assert a.info["radius_spread"] == 0.04 and a.info["radius_distribution"] == "normal"


@pytest.mark.parametrize("kwargs, words", [
    (dict(radius_spread=-0.01), "radius_spread must be finite and >= 0"),
    (dict(radius_spread=float("nan")), "radius_spread must be finite"),
    (dict(radius_spread="wide"), "radius_spread must be a number"),
    (dict(radius_spread=True), "radius_spread must be a number"),
    (dict(radius_distribution="lognormal"), "radius_distribution must be one of uniform, normal"),
    (dict(radius_spread=0.6), "too large for the uniform distribution.*must stay positive"),
    (dict(radius_spread=0.34, radius_distribution="normal"), "too large for the normal distribution"),
    (dict(radius_spread=0.3, die_diameter=2.2 * R), "largest radius"),
])
def test_bad_spread_raises_naming_it(kwargs, words):
    params = {**dict(n=10, die_diameter=20 * R, radius=R, seed=1), **kwargs}
    with pytest.raises(ValueError, match=words):
        packing.deposit(**params)
    if "die_diameter" not in kwargs:  # the cache validates before it builds or names anything
        with pytest.raises(ValueError, match=words):
            presets.cached_deposit(**params, cache_dir="/nonexistent/never-created")


def test_a_spread_the_normal_admits_is_deposited():
    b = packing.deposit(50, 20 * R, R, seed=1, radius_spread=0.3, radius_distribution="normal")
    assert packing.check_geometry(b)["max_overlap"] <= 1e-9 and b.radii.min() > 0


def test_bed_file_keeps_the_radii_and_reads_the_monodisperse_format(tmp_path):
    poly = packing.deposit(200, 10 * R, R, seed=4, radius_spread=0.05)
    presets.bed_file_save(poly, tmp_path / "poly.h5")
    with h5py.File(tmp_path / "poly.h5") as f:
        assert f["compacta"].attrs["format_version"] == 2
        assert f["radii"].attrs["unit"] == "m"
    back = presets.bed_file_load(tmp_path / "poly.h5")
    assert np.array_equal(back.radii, poly.radii) and np.array_equal(back.positions, poly.positions)
    assert back.radius == R and back.info["radius_spread"] == 0.05 and back.info["radius_distribution"] == "uniform"
    # A monodisperse bed is written as before: version 1, no /radii.
    mono = packing.deposit(40, 10 * R, R, seed=4)
    presets.bed_file_save(mono, tmp_path / "mono.h5")
    with h5py.File(tmp_path / "mono.h5") as f:
        assert f["compacta"].attrs["format_version"] == 1 and "radii" not in f
    # A bed file of format version 1 written by the monodisperse code (40 spheres, no /radii) still loads,
    # with every radius R.
    old = presets.bed_file_load(DATA / "monodisperse_bed_format1_n40.h5")
    assert old.n == 40 and not old.polydisperse and np.all(old.radii == R)
    assert np.array_equal(old.positions, packing.deposit(40, 2.2e-3, R, seed=4).positions)
    # A version 2 file without its radii is refused by name.
    with h5py.File(tmp_path / "poly.h5", "a") as f:
        del f["radii"]
    with pytest.raises(presets.BedFileError, match="/radii"):
        presets.bed_file_load(tmp_path / "poly.h5")


def test_cache_keys_the_spread_and_keeps_the_monodisperse_name(tmp_path):
    args = (120, 10 * R, R)
    mono = presets.cache_path(*args, seed=2, cache_dir=tmp_path)
    # The monodisperse name is the one the cache has always used (so existing cached beds stay valid).
    exact = f"ballistic|120|{(10 * R).hex()}|{R.hex()}|2|{packing.ALGORITHM_VERSION}"
    assert mono.name.endswith(hashlib.sha1(exact.encode()).hexdigest()[:10] + ".h5")
    assert presets.cache_path(*args, seed=2, cache_dir=tmp_path, radius_spread=0.0, radius_distribution="normal") == mono
    uniform = presets.cache_path(*args, seed=2, cache_dir=tmp_path, radius_spread=0.03)
    normal = presets.cache_path(*args, seed=2, cache_dir=tmp_path, radius_spread=0.03, radius_distribution="normal")
    assert len({mono, uniform, normal}) == 3
    first = presets.cached_deposit(*args, seed=2, cache_dir=tmp_path, radius_spread=0.03)
    second = presets.cached_deposit(*args, seed=2, cache_dir=tmp_path, radius_spread=0.03)
    assert first.info["cache"] == "built" and second.info["cache"] == "loaded"
    assert np.array_equal(first.radii, second.radii) and np.array_equal(first.positions, second.positions)
    plain = presets.cached_deposit(*args, seed=2, cache_dir=tmp_path)
    assert plain.info["cache"] == "built" and not plain.polydisperse
    spec = presets.bed_from_spec(f"120:{10 * R!r}", seed=2, cache_dir=tmp_path, radius_spread=0.03)
    assert spec.info["cache"] == "loaded" and np.array_equal(spec.radii, first.radii)


def test_bed_rejects_bad_radii():
    with pytest.raises(ValueError, match="radii has 2 entries for 3 spheres"):
        Bed(np.zeros((3, 3)), R, 10 * R, radii=[R, R])
    with pytest.raises(ValueError, match="radii must be positive"):
        Bed(np.zeros((2, 3)), R, 10 * R, radii=[R, -R])


def test_measures_use_each_radius(poly_bed):
    b = poly_bed
    # The solid volume of the whole die is the spheres' volume; a cut region's is the sum of each sphere's
    # share computed alone.
    whole = packing.solid_volume_in_cylinder(b.positions, b.radii, b.die_diameter / 2, 0.0, b.top)
    assert math.isclose(whole, 4 / 3 * np.pi * np.sum(b.radii ** 3), rel_tol=1e-9)
    cyl, lo, hi = packing.core_region(b)
    alone = sum(packing.solid_volume_in_cylinder(b.positions[k], float(b.radii[k]), cyl, lo, hi) for k in range(0, b.n, 7))
    assert math.isclose(packing.solid_volume_in_cylinder(b.positions[::7], b.radii[::7], cyl, lo, hi), alone,
                        rel_tol=1e-12)
    assert 0.5 < packing.bulk_solid_fraction(b) < 0.65
    # Contacts at R_i + R_j: every reported sphere support is a geometric contact.
    z = packing.coordination(b, tol=1e-9)
    resting = np.sum(b.info["supports"] >= 0)
    assert z["pairs"] >= resting


def test_deposit_command_takes_the_spread(tmp_path, capsys):
    from compacta.cli import deposit as deposit_cli
    import argparse
    parser = deposit_cli.configure(argparse.ArgumentParser())
    out = tmp_path / "bed.h5"
    args = parser.parse_args(["--n", "200", "--diameter", "3mm", "--radius", "220um", "--radius-spread", "0.04",
                              "--radius-distribution", "normal", "--no-cache", "--out", str(out)])
    assert deposit_cli.main(args) == 0
    assert "normal radii with standard deviation" in capsys.readouterr().out
    assert presets.bed_file_load(out).info["radius_distribution"] == "normal"
    bad = parser.parse_args(["--preset", "6k", "--radius-spread", "-1"])
    assert deposit_cli.main(bad) == 2
    assert "radius_spread must be finite and >= 0" in capsys.readouterr().err
