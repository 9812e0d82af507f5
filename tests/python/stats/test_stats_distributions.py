"""Force and contact-radius distributions: normalisation and maximum-likelihood recovery of known
parameters from samples drawn by inverse CDF (synthetic_recording.sample_power_exp)."""
import time

import numpy as np
import pytest
from scipy import integrate

import synthetic_recording as sr
from compacta.stats import distributions as d
from compacta.stats.lsq import FitError


def reference_log_normaliser(q, alpha, gamma, lam, c):
    """scipy.integrate.quad in u = x^q, the u^e singularity by the algebraic weight."""
    e = gamma + 1 / q - 2
    g = lambda u: np.exp(-(lam * abs(u - c)) ** alpha) / q  # noqa: E731
    b = c if c > 0 else 1 / lam
    near = integrate.quad(g, 0, b, weight="alg", wvar=(e, 0), epsrel=1e-12, limit=500)[0]
    far = integrate.quad(lambda u: u ** e * g(u), b, np.inf, epsrel=1e-12, limit=500)[0]
    return np.log(near + far)


@pytest.mark.parametrize("q, alpha, gamma, lam, c", [
    (1.0, 1.6, 2.0, 0.77, 0.77),        # elastic pp-like
    (1.36, 2.5, 0.3, 1.2, 0.5),         # q(gamma-1) < 0: integrable singularity at 0
    (1.43, 1.1, 0.31, 0.5, 2.0),        # close to the normalisability limit gamma > 1 - 1/q
    (3.0, 2.0, 1.5, 2.0, 1.0),          # radius-like
    (3.0, 3.0, 1.2, 4.0, -0.3),         # negative a_0
])
def test_normaliser_matches_adaptive_quadrature(q, alpha, gamma, lam, c):
    assert d.log_normaliser(q, alpha, gamma, lam, c) == pytest.approx(
        reference_log_normaliser(q, alpha, gamma, lam, c), abs=1e-7)


def test_density_integrates_to_one_and_is_infinite_where_not_normalisable():
    x = np.linspace(1e-6, 15, 200001)
    pdf = np.exp(d.log_pdf(x, 1.2, 1.7, 1.3, 0.9, 0.8))
    assert integrate.trapezoid(pdf, x) == pytest.approx(1.0, abs=1e-4)
    assert d.log_normaliser(1.5, 1.5, 1.0 - 1 / 1.5 - 0.01, 1.0, 1.0) == np.inf


def check_recovered(fit, truth):
    for name, value in truth.items():
        est = fit.parameters[name]
        assert est.contains(value), f"{name}: {value} not in {est}"
    assert fit.converged


@pytest.mark.parametrize("m, alpha, gamma, seed", [(1.0, 1.6, 2.0, 1), (5.0, 2.5, 0.5, 2), (17.0, 1.3, 1.2, 3)])
def test_particle_particle_forces_recovered(m, alpha, gamma, seed):
    rng = np.random.default_rng(seed)
    x = sr.sample_forces(m, "pp", alpha, gamma, 20000, rng)
    fit = d.fit_forces(x, m, "pp", normalise=False)
    check_recovered(fit, {"alpha": alpha, "gamma": gamma})
    # derived parameters follow the constraints of SPEC 5
    s = (2 + 1 / m) / 3
    assert fit.derived["f_0"].value == pytest.approx(np.sqrt(fit.parameters["alpha"].value - s))
    assert fit.derived["lambda"].contains(np.sqrt(alpha) - 0.5)


@pytest.mark.parametrize("m, alpha, lam, seed", [(1.0, 1.8, 1.3, 4), (5.0, 1.4, 0.8, 5)])
def test_particle_wall_forces_recovered(m, alpha, lam, seed):
    rng = np.random.default_rng(seed)
    x = sr.sample_forces(m, "pw", alpha, lam, 20000, rng)
    fit = d.fit_forces(x, m, "pw", normalise=False)
    check_recovered(fit, {"alpha": alpha, "lambda": lam})
    assert fit.derived["gamma"].value == pytest.approx(2 - (2 + 1 / m) / 3)


def test_contact_radii_recovered():
    rng = np.random.default_rng(6)
    truth = {"alpha": 2.0, "a_0": 1.0, "gamma": 1.5, "lambda": 2.0}
    x = sr.sample_radii(truth["alpha"], truth["a_0"], truth["gamma"], truth["lambda"], 20000, rng)
    check_recovered(d.fit_radii(x, normalise=False), truth)


def test_fit_is_fast_on_a_large_state():
    rng = np.random.default_rng(7)
    x = sr.sample_forces(3.0, "pp", 1.8, 1.6, 100000, rng)
    started = time.perf_counter()
    d.fit_forces(x, 3.0, "pp")
    assert time.perf_counter() - started < 2.0


def test_normalise_divides_by_the_mean_and_too_few_samples_is_an_error():
    rng = np.random.default_rng(8)
    x = sr.sample_forces(1.0, "pp", 1.6, 2.0, 2000, rng)
    a = d.fit_forces(3.7e-3 * x, 1.0, "pp")
    b = d.fit_forces(x / x.mean(), 1.0, "pp", normalise=False)
    assert a.mean == pytest.approx(3.7e-3 * x.mean())
    assert a.parameters["alpha"].value == pytest.approx(b.parameters["alpha"].value, rel=1e-4)
    with pytest.raises(FitError, match="at least"):
        d.fit_forces(x[:10], 1.0, "pp")


def reference_cdf(x, q, alpha, gamma, lam, c):
    """P(X <= x) by scipy.integrate.quad in u = x^q, the u^e singularity by the algebraic weight."""
    e = gamma + 1 / q - 2
    g = lambda u: np.exp(-(lam * abs(u - c)) ** alpha)  # noqa: E731
    total = q * np.exp(d.log_normaliser(q, alpha, gamma, lam, c))
    out = []
    for value in x:
        upper = value ** q
        split = min(upper, c if c > 0 else 1 / lam)
        mass = integrate.quad(g, 0, split, weight="alg", wvar=(e, 0), epsabs=0, epsrel=1e-12, limit=500)[0]
        if upper > split:
            mass += integrate.quad(lambda u: u ** e * g(u), split, upper, epsabs=0, epsrel=1e-12, limit=500)[0]
        out.append(mass / total)
    return np.array(out)


@pytest.mark.parametrize("q, alpha, gamma, lam, c", [
    (1.0, 1.6, 2.0, 0.77, 0.77), (1.36, 2.5, 0.3, 1.2, 0.5), (1.43, 1.1, 0.31, 0.5, 2.0),
    (3.0, 2.0, 1.5, 2.0, 1.0), (3.0, 3.0, 1.2, 4.0, -0.3)])
def test_cdf_matches_adaptive_quadrature(q, alpha, gamma, lam, c):
    x = np.array([1e-4, 0.01, 0.1, 0.5, 0.9, 1.0, 1.3, 2.0, 4.0])
    assert np.allclose(d.cdf(x, q, alpha, gamma, lam, c), reference_cdf(x, q, alpha, gamma, lam, c), atol=3e-5)


@pytest.mark.parametrize("kind, seed", [("pp", 21), ("pw", 22), ("radius", 23)])
def test_samples_from_the_model_pass_the_ks_flag(kind, seed):
    rng = np.random.default_rng(seed)
    if kind == "radius":
        fit = d.fit_radii(sr.sample_radii(2.0, 1.0, 1.5, 2.0, 8000, rng), normalise=False)
    else:
        fit = d.fit_forces(sr.sample_forces(3.0, kind, 1.7, 1.4, 8000, rng), 3.0, kind, normalise=False)
    assert fit.describes_data and fit.ks_p_value >= d.KS_P_MIN
    assert fit.ks_statistic < 1.63 / np.sqrt(8000)          # the Kolmogorov 1 % critical value
    gof = fit.to_json()["goodness_of_fit"]
    assert gof["describes_data"] is True and gof["ks_statistic"] == fit.ks_statistic
    assert fit.identifiable


def test_samples_from_another_distribution_are_flagged():
    rng = np.random.default_rng(24)
    # two well separated force populations: no single member of the family fits them
    x = np.concatenate([rng.gamma(20.0, 0.02, 4000), rng.gamma(20.0, 0.1, 4000)])
    for fit in (d.fit_forces(x, 1.0, "pp"), d.fit_forces(x, 1.0, "pw"), d.fit_radii(x)):
        assert not fit.describes_data
        assert fit.to_json()["goodness_of_fit"]["describes_data"] is False


def test_a_radius_fit_the_data_do_not_determine_is_reported_as_such():
    # u = (a/a_av)^3 gamma distributed: the limit a_0 -> -inf, lambda -> 0 of the radius form, where a
    # ridge of parameters gives the same density. The fit describes the data but cannot name parameters.
    rng = np.random.default_rng(9)
    fit = d.fit_radii(rng.gamma(2.5, 1.0, 5000) ** (1 / 3))
    assert fit.describes_data
    assert not fit.identifiable
    j = fit.to_json()
    for name in ("alpha", "a_0", "gamma", "lambda"):
        entry = j[name]
        if entry.get("identifiable") is False:
            assert entry["ci95"] == [None, None] and entry["not_identifiable"]
        else:
            low, high = entry["ci95"]
            assert high - low <= d.NOT_IDENTIFIED_WIDTH * max(abs(entry["value"]), 1.0)
    assert j["identifiable"] is False


def test_no_reported_interval_is_wider_than_the_identifiability_rule():
    # few samples near the alpha -> 1 constraint of the wall form: wide intervals become "not identifiable"
    for seed in range(30, 36):
        rng = np.random.default_rng(seed)
        fit = d.fit_forces(sr.sample_forces(1.0, "pw", 1.05, 1.0, 60, rng), 1.0, "pw", normalise=False)
        for name, est in fit.parameters.items():
            if est.identifiable:
                low, high = est.ci95
                assert high - low <= d.NOT_IDENTIFIED_WIDTH * abs(est.value), (seed, name, est)
            else:
                assert est.ci95 == (None, None)
