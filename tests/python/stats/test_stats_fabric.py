"""Fabric coefficients from contact normals drawn from a known xi(theta)."""
import numpy as np
import pytest

import synthetic_recording as sr
from compacta.stats import fabric

TRUTH = {"a20": 0.4, "a40": -0.25, "a60": 0.1}


def normals(n, seed, coefficients=TRUTH):
    return sr.sample_normals(coefficients["a20"], coefficients["a40"], coefficients["a60"], n,
                             np.random.default_rng(seed))


def test_legendre_polynomials_and_normalisation():
    x = np.linspace(0, 1, 10001)
    p2, p4, p6 = fabric.legendre(x)
    assert p2[-1] == p4[-1] == p6[-1] == 1.0
    for p in (p2, p4, p6):                        # orthogonal to 1: p(x) integrates to 1 on [0, 1]
        assert np.trapz(p, x) == pytest.approx(0.0, abs=1e-7)
    assert np.trapz(p2 * p4, x) == pytest.approx(0.0, abs=1e-7)
    assert np.trapz(p2 * p2, x) == pytest.approx(1 / 5, abs=1e-7)


def test_projection_recovers_coefficients():
    x = fabric.axial_cosine(normals(40000, seed=1))
    est = fabric.projection(x)
    for name, truth in TRUTH.items():
        assert est[name].contains(truth), f"{name}: {truth} not in {est[name]}"


def test_force_weighted_projection_with_direction_free_forces():
    n = normals(40000, seed=2)
    forces = np.random.default_rng(3).exponential(1.0, n.shape[0])
    est = fabric.projection(fabric.axial_cosine(n), forces)
    for name, truth in TRUTH.items():
        assert est[name].contains(truth)


def test_third_order_fit_recovers_and_first_order_is_rejected():
    x = fabric.axial_cosine(normals(40000, seed=4))
    third = fabric.fit_expansion(x, order=3, bins=18)
    for name, truth in TRUTH.items():
        assert third[name].contains(truth), f"{name}: {truth} not in {third[name]}"
    assert third["p_value"] > 0.01
    first = fabric.fit_expansion(x, order=1, bins=18)
    assert first["p_value"] < 1e-6                   # a first-order expansion is not enough
    assert first["chi2"] / first["dof"] > 3 * third["chi2"] / third["dof"]


def test_isotropic_normals_give_zero_coefficients():
    x = fabric.axial_cosine(normals(20000, seed=5, coefficients={"a20": 0, "a40": 0, "a60": 0}))
    for est in list(fabric.projection(x).values()) + [fabric.fit_expansion(x, order=3)[n] for n in TRUTH]:
        assert est.contains(0.0)


def test_summary_splits_strong_contacts():
    n = normals(5000, seed=6)
    forces = np.random.default_rng(7).exponential(1.0, 5000)
    summary = fabric.fabric_summary(n, forces)
    assert summary["all"]["count"]["n"] == 5000
    assert summary["strong"]["force"]["n"] == int(np.sum(forces > forces.mean()))
    assert set(summary["all"]["force"]["fit"]) == {"order1", "order2", "order3"}
    assert "error" in fabric.fabric_summary(n[:10], forces[:10])["all"]["count"]
