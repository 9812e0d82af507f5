"""StorakersPlastic(unloading=ElasticUnloading(...)) through Python: the law's parameters and errors, the
history written by the recorder and read back, and the springback scene (scenes/springback.py) on a small
bed: the gap recovers a little and the contacts keep their residual overlaps, where the path-independent law
springs back to the touching state."""
from __future__ import annotations

import os
import runpy

import numpy as np
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)
import h5py  # noqa: E402

SCENE = os.path.join(os.path.dirname(__file__), "..", "..", "scenes", "springback.py")
R = 220e-6
KAPPA, M, E, NU = 1e9, 5.0, 200e9, 0.3


def unloading_law():
    return compacta.StorakersPlastic(kappa=KAPPA, m=M, unloading=compacta.ElasticUnloading(E=E, nu=NU))


def test_law_parameters_and_errors():
    law = unloading_law()
    assert law.kappa == KAPPA and law.m == M
    assert law.unloading.E == E and law.unloading.nu == NU
    assert "ElasticUnloading(E=" in repr(law)
    assert compacta.StorakersPlastic(kappa=KAPPA, m=M).unloading is None
    with pytest.raises(compacta.InputError, match="E must be"):
        compacta.ElasticUnloading(E=-1.0, nu=0.3)
    with pytest.raises(compacta.InputError, match="Poisson"):
        compacta.ElasticUnloading(E=E, nu=0.6)
    with pytest.raises(TypeError):
        compacta.StorakersPlastic(kappa=KAPPA, m=M, unloading=compacta.HertzElastic(E=E, nu=NU))
    with pytest.raises(compacta.InputError, match="step"):
        compacta.PunchWithdrawal(step=0.0)


def test_branch_from_python_matches_the_formula():
    gamma_max = 0.05 * R
    branch = unloading_law().pair_with_history(R, R, gamma_max)
    gamma_r = residual_overlap(np.array([gamma_max]), R)[0]
    assert 0 < gamma_r < gamma_max
    assert branch.residual_overlap == pytest.approx(gamma_r, rel=1e-12)
    gamma = np.linspace(gamma_r, gamma_max, 7)
    s = (gamma - gamma_r) / (gamma_max - gamma_r)
    np.testing.assert_allclose(branch.force(gamma), branch.max_force * s**1.5, rtol=1e-12, atol=0)
    plastic = compacta.StorakersPlastic(kappa=KAPPA, m=M).pair(R, R)
    assert branch.force(2 * gamma_max) == plastic.force(2 * gamma_max)  # reloading: the plastic law
    assert branch.force(0.5 * gamma_r) == 0.0


@pytest.fixture(scope="module")
def scene_module():
    return runpy.run_path(SCENE, run_name="springback_scene")


@pytest.fixture(scope="module")
def bed():
    return compacta.packing.deposit(n=120, die_diameter=10 * R, radius=R, seed=3)


@pytest.fixture(scope="module")
def springback(scene_module, bed, tmp_path_factory):
    out = tmp_path_factory.mktemp("springback") / "springback.h5"
    result = scene_module["compact_and_withdraw"](bed, unloading_law(), rho=0.8, out=str(out))
    result["out"] = str(out)
    return result


@pytest.fixture(scope="module")
def path_independent(scene_module, bed):
    # It springs back by tens of percent: coarser withdrawal steps.
    return scene_module["compact_and_withdraw"](bed, compacta.StorakersPlastic(kappa=KAPPA, m=M), rho=0.8,
                                                withdrawal_strain=4e-3)


def residual_overlap(gamma_max, radius):
    """gamma_r of the unloading branch for a pair of spheres of this radius, computed here from SPEC's
    Storakers law and E* = E / (2 (1 - nu^2))."""
    law = compacta.StorakersPlastic(kappa=KAPPA, m=M).pair(radius, radius)
    f_max = law.force(gamma_max)
    a_max = law.contact_radius(gamma_max)
    e_star = E / (2 * (1 - NU**2))
    return np.maximum(gamma_max - 3 * f_max / (4 * e_star * a_max), 0.0)


def test_springback_recovers_a_little_and_keeps_residual_overlaps(springback):
    loaded, unloaded = springback["loaded"], springback["unloaded"]
    assert loaded["sigma_upper"] > 0 and unloaded["sigma_upper"] == 0.0
    # The gap grew, and the bed kept most of its plastic compaction.
    assert unloaded["punch_gap"] > loaded["punch_gap"]
    assert springback["springback"] > 0
    assert unloaded["density"] > 0.9 * loaded["density"]
    scene = springback["scene"]
    pairs = scene.pair_contacts()
    assert np.all(scene.radii == R)  # a monodisperse bed: one pair law
    assert len(pairs["overlap"]) > scene.n_particles  # contacts stay closed: residual overlaps
    gamma_r = residual_overlap(pairs["max_overlap"], R)
    assert np.all(gamma_r > 0)
    # Every pair contact lies on its branch: at or above gamma_r only if it still carries force (the die's
    # residual radial stress), otherwise at or below it, with no force.
    carrying = pairs["force"] > 0
    assert np.all(pairs["overlap"][carrying] > gamma_r[carrying] * (1 - 1e-12))
    assert np.all(pairs["overlap"][~carrying] <= gamma_r[~carrying] * (1 + 1e-12))
    # And close to gamma_r: the elastic part of the overlap is what the withdrawal gave back.
    relative = pairs["overlap"] / gamma_r
    assert 0.9 < np.median(relative) <= 1 + 1e-12
    # gamma_r is most of gamma_max: the plastic part of the overlap stays.
    assert np.median(gamma_r / pairs["max_overlap"]) > 0.5


def test_path_independent_law_springs_back_to_touching(path_independent, springback):
    unloaded = path_independent["unloaded"]
    scene = path_independent["scene"]
    pairs = scene.pair_contacts()
    # Without history every overlap returns to (near) zero: the bed springs back to the touching state.
    assert unloaded["sigma_upper"] == 0.0
    assert pairs["overlap"].size == 0 or pairs["overlap"].max() < 1e-6 * R
    assert path_independent["springback"] > 3 * springback["springback"]
    assert unloaded["density"] < springback["unloaded"]["density"]
    assert "max_overlap" not in pairs


def test_recorder_writes_the_history(springback):
    scene = springback["scene"]
    pairs, walls = scene.pair_contacts(), scene.wall_contacts()
    with h5py.File(springback["out"], "r") as f:
        assert "max_overlap" in f["contacts/pair"] and "max_overlap" in f["contacts/wall"]
        assert f["contacts/pair/max_overlap"].attrs["unit"] in ("m", b"m")
        assert f["parameters"].attrs["unloading_youngs_modulus"] == E
        assert f["parameters"].attrs["unloading_poisson_ratio"] == NU
    rec = compacta.recording.open(springback["out"])
    last = len(rec) - 1
    c = rec.pair_contacts(last)
    np.testing.assert_array_equal(c["max_overlap"], pairs["max_overlap"])
    np.testing.assert_array_equal(c["overlap"], pairs["overlap"])
    np.testing.assert_array_equal(c["force"], pairs["force"])
    w = rec.wall_contacts(last)
    np.testing.assert_array_equal(w["max_overlap"], walls["max_overlap"])
    # The recorded history never decreases for a contact, and is at least the record's overlap.
    assert np.all(c["max_overlap"] >= c["overlap"])
    loaded = rec.pair_contacts(springback["loaded_step"] - 1)
    before = {(i, j): g for i, j, g in zip(loaded["i"], loaded["j"], loaded["max_overlap"])}
    assert all(g >= before[(i, j)] for i, j, g in zip(c["i"], c["j"], c["max_overlap"]) if (i, j) in before)
    assert sum((i, j) in before for i, j in zip(c["i"], c["j"])) > 0.9 * len(c["i"])


def test_printed_recording_shows_the_peak_stress_and_the_densest_record(springback):
    with compacta.open(springback["out"]) as rec:
        sigma, rho = rec.observables["sigma_upper"], rec.observables["density"]
        peak, densest = int(np.argmax(sigma)), int(np.argmax(rho))
        assert 0 < peak < len(rec) - 1 and sigma[-1] < 1e-3 * sigma[peak]    # withdrawn: the end hides the peak
        text = repr(rec)
    assert f"peak {sigma[peak]:.4g} Pa at record {peak}" in text
    assert f"(densest {rho[densest]:.4f} at record {densest})" in text
