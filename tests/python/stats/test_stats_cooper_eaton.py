"""Cooper-Eaton fits (compacta.stats.cooper_eaton) against curves made from the equation itself: exact data give
the parameters back whatever the order of the terms, noisy data give intervals that cover the truth at about
their nominal rate, and curves that do not determine two terms are refused with the reason."""
import numpy as np
import pytest

from compacta.stats import cooper_eaton as ce
from compacta.stats.compaction_equations import EquationFitError

PRESSURES = np.geomspace(1e6, 5e9, 40)  # Pa
D0 = 0.45
TRUTH = {"a_1": 0.40, "k_1": 2e7, "a_2": 0.50, "k_2": 8e8}


def density(p, a1, k1, a2, k2, d0=D0):
    """D from F = (1 - D_0/D)/(1 - D_0)."""
    f = ce.model(p, a1, k1, a2, k2)
    return d0 / (1.0 - f * (1.0 - d0))


def test_fractional_compaction_is_the_share_of_voids_gone():
    assert ce.fractional_compaction(D0, D0) == pytest.approx(0.0, abs=1e-15)
    assert ce.fractional_compaction(1.0, D0) == pytest.approx(1.0, rel=1e-15)
    # V proportional to 1/D: (1/D0 - 1/D)/(1/D0 - 1)
    d = 0.7
    assert ce.fractional_compaction(d, D0) == pytest.approx((1 / D0 - 1 / d) / (1 / D0 - 1), rel=1e-14)


@pytest.mark.parametrize("swap", [False, True])
def test_exact_curve_gives_its_parameters(swap):
    a1, k1, a2, k2 = TRUTH.values()
    rho = density(PRESSURES, a2, k2, a1, k1) if swap else density(PRESSURES, a1, k1, a2, k2)
    fit = ce.cooper_eaton(rho, PRESSURES, D0)
    for name, value in TRUTH.items():           # term 1 is the lower pressure scale, however it was written
        assert fit[name].value == pytest.approx(value, rel=1e-7), name
        assert fit[name].contains(value)
    assert fit["a_sum"].value == pytest.approx(a1 + a2, rel=1e-7)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)
    assert fit.points == PRESSURES.size
    out = fit.to_json()
    assert out["fit"]["pressure_range"] == [PRESSURES.min(), PRESSURES.max()]
    assert out["k_1"]["ci95"][0] < out["k_1"]["value"] < out["k_1"]["ci95"][1]


def test_noisy_curves_are_covered_at_about_the_nominal_rate():
    rng = np.random.default_rng(7)
    pressures = PRESSURES[PRESSURES >= 1e7]           # F >= 0.05 there: the noise keeps every state loaded
    f = ce.model(pressures, *TRUTH.values())
    trials, covered = 40, {name: 0 for name in TRUTH}
    for _ in range(trials):
        noisy = f + rng.normal(0.0, 3e-3, f.size)
        fit = ce.cooper_eaton(D0 / (1.0 - noisy * (1.0 - D0)), pressures, D0)
        for name, value in TRUTH.items():
            covered[name] += fit[name].contains(value)
    # 95 % intervals: 38 of 40 expected; 33 or fewer would be 3.6 standard deviations below
    assert all(count >= 34 for count in covered.values()), covered


def test_one_process_is_not_two():
    pressures = PRESSURES[PRESSURES >= 2e7]
    rho = density(pressures, 0.8, 1e8, 0.0, 1e9)
    with pytest.raises(EquationFitError, match="cannot be told apart|share a_i = 0|ran to the end"):
        ce.cooper_eaton(rho, pressures, D0)
    assert "error" in ce.fit_json(rho, pressures, D0)


def test_bad_curves_are_named():
    rho = density(PRESSURES, *TRUTH.values())
    with pytest.raises(EquationFitError, match="5 states"):
        ce.cooper_eaton(rho[:5], PRESSURES[:5], D0)
    with pytest.raises(EquationFitError, match="not denser than the initial density"):
        ce.cooper_eaton(rho, PRESSURES, 0.9)
    with pytest.raises(ValueError, match="initial density must lie in"):
        ce.cooper_eaton(rho, PRESSURES, 1.0)
    with pytest.raises(EquationFitError, match="same pressure"):
        ce.cooper_eaton(rho[:8], np.full(8, 1e8), D0)


def test_the_window_selects_the_states():
    rho = density(PRESSURES, *TRUTH.values())
    fit = ce.cooper_eaton(rho, PRESSURES, D0, pressure_range=(1e7, None))
    assert fit.points == int(np.sum(PRESSURES >= 1e7))
    assert fit.to_json()["fit"]["requested_pressure_range"] == [1e7, None]
    assert fit["k_2"].value == pytest.approx(TRUTH["k_2"], rel=1e-6)
