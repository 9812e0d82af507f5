"""Heckel and Kawakita fits (compacta.stats.compaction_equations) against curves made from their own closed forms:
exact data give the parameters back, noisy data give intervals that cover the truth at their nominal rate, and
the pressure window and bad curves are handled as doc/statistics.md says."""
import math

import numpy as np
import pytest

from compacta.stats import compaction_equations as ce

PRESSURES = np.geomspace(1e7, 5e9, 25)  # Pa


def heckel_density(p, k, a):
    return 1.0 - np.exp(-(k * p + a))


def kawakita_density(p, d0, a, b):
    return d0 / (1.0 - a * b * p / (1.0 + b * p))


def test_exact_heckel_curve_gives_its_parameters():
    k, a, d0 = 1.8e-10, 0.99, 0.49
    fit = ce.heckel(heckel_density(PRESSURES, k, a), PRESSURES, initial_density=d0)
    assert fit["k"].value == pytest.approx(k, rel=1e-9)
    assert fit["A"].value == pytest.approx(a, rel=1e-9)
    assert fit["P_y"].value == pytest.approx(1.0 / k, rel=1e-9)
    assert fit["D_A"].value == pytest.approx(1.0 - math.exp(-a), rel=1e-9)
    assert fit["D_B"].value == pytest.approx(1.0 - math.exp(-a) - d0, rel=1e-9)
    assert fit.line.r_squared == pytest.approx(1.0, abs=1e-12)
    assert fit.line.n == PRESSURES.size


def test_exact_kawakita_curve_gives_its_parameters():
    d0, a, b = 0.49, 0.45, 1.0 / 3e8
    fit = ce.kawakita(kawakita_density(PRESSURES, d0, a, b), PRESSURES, d0)
    assert fit["a"].value == pytest.approx(a, rel=1e-9)
    assert fit["b"].value == pytest.approx(b, rel=1e-9)
    assert fit["P_K"].value == pytest.approx(1.0 / b, rel=1e-9)
    assert fit.line.r_squared == pytest.approx(1.0, abs=1e-12)


def coverage(make_fit, truths, trials=400, seed=3):
    rng = np.random.default_rng(seed)
    hits = {name: 0 for name in truths}
    for _ in range(trials):
        fit = make_fit(rng)
        for name, truth in truths.items():
            hits[name] += fit[name].contains(truth)
    return {name: count / trials for name, count in hits.items()}


def test_heckel_intervals_cover_the_truth_at_95_percent():
    k, a = 1.8e-10, 0.99
    exact = -np.log1p(-heckel_density(PRESSURES, k, a))

    def noisy(rng):  # Gaussian noise on the Heckel ordinate: the model the interval assumes
        ordinate = exact + rng.normal(0.0, 0.01, PRESSURES.size)
        return ce.heckel(1.0 - np.exp(-ordinate), PRESSURES)
    rates = coverage(noisy, {"k": k, "A": a, "P_y": 1.0 / k, "D_A": 1.0 - math.exp(-a)})
    for name, rate in rates.items():
        assert 0.91 <= rate <= 0.99, (name, rate)


def test_kawakita_intervals_cover_the_truth_at_95_percent():
    d0, a, b = 0.49, 0.45, 1.0 / 3e8
    strain = 1.0 - d0 / kawakita_density(PRESSURES, d0, a, b)
    exact = PRESSURES / strain

    def noisy(rng):  # Gaussian noise on P/C
        ordinate = exact + rng.normal(0.0, 0.01 * exact.mean(), PRESSURES.size)
        return ce.kawakita(d0 / (1.0 - PRESSURES / ordinate), PRESSURES, d0)
    rates = coverage(noisy, {"a": a, "P_K": 1.0 / b, "b": b})
    for name, rate in rates.items():
        assert 0.91 <= rate <= 0.99, (name, rate)


def test_window_takes_only_the_states_inside_it():
    rho = heckel_density(PRESSURES, 1.8e-10, 0.99)
    rho = np.where(PRESSURES < 1e8, rho - 0.05, rho)  # a curved start that the window leaves out
    whole = ce.heckel(rho, PRESSURES)
    windowed = ce.heckel(rho, PRESSURES, (1e8, None))
    inside = PRESSURES >= 1e8
    assert windowed.line.n == inside.sum() and whole.line.n == PRESSURES.size
    assert windowed.pressure_range == (PRESSURES[inside].min(), PRESSURES.max())
    assert windowed["k"].value == pytest.approx(1.8e-10, rel=1e-9)
    assert whole.line.r_squared < 0.999
    assert windowed.to_json()["fit"]["requested_pressure_range"] == [1e8, None]


def test_unloaded_states_are_left_out():
    rho = heckel_density(PRESSURES, 1.8e-10, 0.99)
    with_unloaded = np.concatenate([[0.45, 0.5], rho])
    pressure = np.concatenate([[0.0, 0.0], PRESSURES])
    assert ce.heckel(with_unloaded, pressure).line.n == PRESSURES.size


@pytest.mark.parametrize("window, message", [((1e8, 1e7), "must lie below"), ((1e8, 1e8), "must lie below")])
def test_bad_window_is_a_value_error(window, message):
    with pytest.raises(ValueError, match=message):
        ce.heckel(heckel_density(PRESSURES, 1.8e-10, 0.99), PRESSURES, window)


def test_too_few_states_is_a_fit_error_and_fit_equations_reports_it():
    rho = heckel_density(PRESSURES, 1.8e-10, 0.99)
    with pytest.raises(ce.EquationFitError, match="at least 3"):
        ce.heckel(rho, PRESSURES, (4e9, None))
    out = ce.fit_equations(rho, PRESSURES, 0.49, (4e9, None))
    assert "at least 3" in out["heckel"]["error"] and "at least 3" in out["kawakita"]["error"]


def test_density_not_above_the_initial_one_is_a_fit_error():
    rho = heckel_density(PRESSURES, 1.8e-10, 0.99)
    with pytest.raises(ce.EquationFitError, match="not denser than the initial density"):
        ce.kawakita(rho, PRESSURES, float(rho[3]))
    with pytest.raises(ValueError, match="initial density"):
        ce.kawakita(rho, PRESSURES, 1.2)


def test_falling_density_is_a_fit_error():
    with pytest.raises(ce.EquationFitError, match="does not rise with pressure"):
        ce.heckel(heckel_density(PRESSURES, 1.8e-10, 0.99)[::-1], PRESSURES)


def test_json_has_every_parameter_as_an_estimate():
    rho = kawakita_density(PRESSURES, 0.49, 0.45, 1.0 / 3e8)
    out = ce.fit_equations(rho, PRESSURES, 0.49)
    for name, params in (("heckel", ("k", "A", "P_y", "D_A", "D_0", "D_B")), ("kawakita", ("a", "b", "P_K"))):
        for p in params:
            assert set(out[name][p]) >= {"value", "ci95"}, (name, p)
        assert out[name]["fit"]["points"] == PRESSURES.size
        assert 0.0 < out[name]["fit"]["r_squared"] <= 1.0


def test_tiny_pressures_give_the_same_fit_scaled():
    """A law of tiny stiffness (kappa = 1e-200 Pa) has pressures whose squares underflow: the fit is the same
    as at ordinary pressures, scaled, and raises no floating-point warning."""
    import warnings
    d0, a, b = 0.49, 0.45, 1.0 / 3e8
    rho = kawakita_density(PRESSURES, d0, a, b) + np.linspace(0, 1e-4, PRESSURES.size) ** 2
    scale = 1e-210
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tiny = ce.fit_equations(rho, PRESSURES * scale, d0)
    ordinary = ce.fit_equations(rho, PRESSURES, d0)
    for name, key, power in (("heckel", "P_y", 1), ("heckel", "k", -1), ("kawakita", "P_K", 1),
                             ("kawakita", "a", 0)):
        for got, want in zip([tiny[name][key]["value"]] + tiny[name][key]["ci95"],
                             [ordinary[name][key]["value"]] + ordinary[name][key]["ci95"]):
            assert got == pytest.approx(want * scale ** power, rel=1e-9), (name, key)
    assert tiny["kawakita"]["fit"]["r_squared"] == pytest.approx(ordinary["kawakita"]["fit"]["r_squared"], rel=1e-12)


def test_line_through_the_origin_is_fitted():
    """A Heckel line with A = 0 exactly (the intercept is then 0): no division by it."""
    p = np.array([1.0, 2.0, 3.0, 4.0]) * 1e8
    fit = ce.heckel(1.0 - np.exp(-1e-9 * p), p)
    assert fit["A"].value == pytest.approx(0.0, abs=1e-12) and fit["k"].value == pytest.approx(1e-9, rel=1e-9)
