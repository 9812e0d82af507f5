"""Jamming, pressure and campaign fits recover known parameters inside their 95 % intervals."""
import numpy as np
import pytest

from compacta.stats import jamming
from compacta.stats.lsq import FitError

TRUE_JAMMING = dict(rho_c=0.60, Z_c=4.2, Z_0=9.0, theta=0.55)


def jamming_data(seed, noise=0.03, n=40):
    rng = np.random.default_rng(seed)
    rho = np.linspace(0.605, 0.90, n)
    t = TRUE_JAMMING
    z = t["Z_c"] + t["Z_0"] * (rho - t["rho_c"]) ** t["theta"] + rng.normal(0, noise, n)
    return rho, z


def test_jamming_fit_recovers_parameters_inside_intervals():
    rho, z = jamming_data(seed=11)
    fit = jamming.fit_jamming(rho, z)
    for name, truth in TRUE_JAMMING.items():
        est = fit[name]
        assert est.contains(truth), f"{name}: {truth} not in {est}"
        assert est.ci95[0] < est.value < est.ci95[1] or any(est.at_bound)
    assert fit.fit.dof == 36


def test_profile_interval_of_rho_c_is_asymmetric_and_stays_below_the_data():
    """rho_c and theta are correlated: the profile interval is not the symmetric covariance one, and
    rho_c never exceeds the lowest loaded density."""
    rho, z = jamming_data(seed=11)
    fit = jamming.fit_jamming(rho, z)
    low, high = fit["rho_c"].ci95
    assert high <= rho.min()
    assert abs((fit["rho_c"].value - low) - (high - fit["rho_c"].value)) > 0.1 * (high - low)


def test_noise_free_curve_is_recovered_exactly():
    rho = np.linspace(0.61, 0.9, 30)
    t = TRUE_JAMMING
    z = t["Z_c"] + t["Z_0"] * (rho - t["rho_c"]) ** t["theta"]
    fit = jamming.fit_jamming(rho, z + 1e-9 * np.sin(np.arange(30)))
    for name, truth in t.items():
        assert fit.value(name) == pytest.approx(truth, rel=1e-4)


def pressure_data(seed, noise=0.04, n=30):
    rng = np.random.default_rng(seed)
    rho = np.linspace(0.62, 0.92, n)
    sigma = 3e8 * (rho - 0.6) ** 2.4 * np.exp(rng.normal(0, noise, n))
    return rho, sigma


def test_pressure_fit_at_given_rho_c():
    rho, sigma = pressure_data(seed=5)
    fit = jamming.fit_pressure(rho, sigma, rho_c=0.6)
    assert fit["K"].contains(3e8)
    assert fit["beta"].contains(2.4)
    assert fit.fit.dof == 28


def test_pressure_fit_with_free_rho_c():
    rho, sigma = pressure_data(seed=5)
    fit = jamming.fit_pressure(rho, sigma, rho_c=None)
    for name, truth in (("rho_c", 0.6), ("K", 3e8), ("beta", 2.4)):
        assert fit[name].contains(truth), f"{name}: {truth} not in {fit[name]}"


def test_pressure_envelope_contains_the_conditional_interval():
    rho, sigma = pressure_data(seed=5)
    from compacta.stats.estimate import Estimate
    rho_c = Estimate(0.6, (0.595, 0.605))
    envelope = jamming.pressure_envelope(rho, sigma, rho_c)
    conditional = jamming.fit_pressure(rho, sigma, 0.6)["beta"].ci95
    assert envelope["beta"][0] <= conditional[0] and conditional[1] <= envelope["beta"][1]


def test_state_on_rho_c_is_left_out_of_the_log_fit():
    rho, sigma = pressure_data(seed=5)
    fit = jamming.fit_pressure(np.r_[0.6, rho], np.r_[1.0, sigma], rho_c=0.6)
    assert fit.fit.n_points == rho.size


def test_too_few_points_is_a_clear_error():
    with pytest.raises(FitError, match="at least 5"):
        jamming.fit_jamming([0.6, 0.7, 0.8], [4, 5, 6])
    with pytest.raises(FitError, match="at least 3"):
        jamming.fit_pressure([0.7, 0.8], [1.0, 2.0], rho_c=0.6)


M = np.array([1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17.0])


def test_campaign_beta_of_m():
    rng = np.random.default_rng(2)
    beta = 1.2 + (3.0 - 1.2) / M + rng.normal(0, 0.03, M.size)
    fit = jamming.fit_beta_of_m(M, beta, beta_std=np.full(M.size, 0.03))
    assert fit["beta_1"].contains(3.0) and fit["beta_inf"].contains(1.2)


def test_campaign_k_of_m():
    rng = np.random.default_rng(3)
    k = 1e8 ** (1 / M) * 5e8 ** (1 - 1 / M) * np.exp(rng.normal(0, 0.03, M.size))
    fit = jamming.fit_k_of_m(M, k)
    assert fit["K_1"].contains(1e8) and fit["K_inf"].contains(5e8)
    assert fit["K_1"].ci95[0] > 0


def test_rho_floor_bounds_rho_c_from_below():
    # Loaded states only well above jamming: the data alone hardly fix rho_c; a state seen unjammed at
    # rho = 0.61 must keep the fitted rho_c (and its interval) at or above 0.61.
    import numpy as np
    from compacta.stats import jamming
    rng = np.random.default_rng(3)
    rho = np.linspace(0.62, 0.85, 20)
    z = 5.5 + 12.0 * (rho - 0.605) ** 0.6 + rng.normal(scale=0.05, size=rho.size)
    fit = jamming.fit_jamming(rho, z, rho_floor=0.61)
    est = fit["rho_c"]
    assert 0.61 <= est.value <= 0.62
    assert est.ci95[0] >= 0.61 - 1e-12


def test_spacing_weights_are_the_trapezoid_rule_scaled_to_mean_one():
    assert np.allclose(jamming.spacing_weights([0.60, 0.61, 0.62, 0.63]), [0.5, 1, 1, 0.5] / np.mean([0.5, 1, 1, 0.5]))
    # Order does not matter: each state keeps its own weight.
    w = jamming.spacing_weights([0.62, 0.60, 0.63, 0.61])
    assert np.allclose(w, np.array([1, 0.5, 0.5, 1]) / 0.75)


def test_weighted_jamming_fit_does_not_depend_on_where_the_states_were_taken():
    """A curve that is not one power law, sampled uniformly or as the punch's jamming schedule takes it (16x
    denser over the first 0.03 past jamming): the weighted fit finds the same exponent from both samplings,
    the unweighted one is pulled towards the dense states' local exponent."""
    def curve(r):
        return 6 + 10 * (r - 0.6) ** 0.5 + 20 * (r - 0.6) ** 1.5
    uniform = np.arange(0.6005, 0.85, 0.001)
    schedule = np.r_[np.arange(0.6005, 0.63, 0.0006), np.arange(0.63, 0.85, 0.01)]
    theta = jamming.fit_jamming(uniform, curve(uniform)).value("theta")
    assert abs(jamming.fit_jamming(schedule, curve(schedule)).value("theta") - theta) < 0.02
    assert abs(jamming.fit_jamming(schedule, curve(schedule), weighted=False).value("theta") - theta) > 0.05
