"""interpolate_curve (a compaction curve read at other densities) and contacts_per_particle (non-zero
contacts per particle, walls once), the helpers bench/ compares runs with."""
from __future__ import annotations

import numpy as np
import pytest

from compacta.stats.coordination import contacts_per_particle
from compacta.stats.curves import interpolate_curve

RHO = np.array([0.60, 0.65, 0.70, 0.75])
SIGMA = np.array([1e3, 1e5, 1e6, 4e6])


def test_linear_between_states_and_exact_at_them():
    got = interpolate_curve(RHO, SIGMA, [0.60, 0.625, 0.70, 0.74])
    np.testing.assert_allclose(got, [1e3, 0.5 * (1e3 + 1e5), 1e6, 1e6 + 0.8 * 3e6], rtol=1e-14)
    assert isinstance(interpolate_curve(RHO, SIGMA, 0.65), float)


def test_outside_the_recorded_range_is_nan_or_clamped():
    at = [0.55, 0.80]
    assert np.isnan(interpolate_curve(RHO, SIGMA, at)).all()
    np.testing.assert_array_equal(interpolate_curve(RHO, SIGMA, at, outside="clamp"), [1e3, 4e6])
    with pytest.raises(ValueError, match="outside"):
        interpolate_curve(RHO, SIGMA, at, outside="zero")


def test_snap_reads_a_density_next_to_the_last_state_as_that_state():
    assert np.isnan(interpolate_curve(RHO, SIGMA, 0.75 + 5e-5))
    assert interpolate_curve(RHO, SIGMA, 0.75 + 5e-5, snap=1e-4) == 4e6


def test_non_finite_states_are_dropped():
    sigma = SIGMA.copy()
    sigma[1] = np.nan
    assert interpolate_curve(RHO, sigma, 0.65) == pytest.approx(1e3 + 0.5 * (1e6 - 1e3), rel=1e-14)
    assert np.isnan(interpolate_curve(RHO, np.full(4, np.nan), [0.6, 0.7])).all()


def test_log_is_geometric_between_positive_values_and_linear_otherwise():
    assert interpolate_curve(RHO, SIGMA, 0.625, log=True) == pytest.approx(1e4, rel=1e-12)
    assert interpolate_curve([0.6, 0.7], [0.0, 2.0], 0.65, log=True) == pytest.approx(1.0, rel=1e-14)
    # Two states at the same density: the first one's value, as for a zero-length bracket.
    assert interpolate_curve([0.6, 0.6], [3.0, 5.0], 0.6, log=True, outside="clamp") == pytest.approx(3.0, rel=1e-14)


def test_contacts_per_particle_counts_pairs_twice_and_walls_once_at_the_stats_threshold():
    r = 1e-4
    radii = np.full(4, r)
    eps = 5e-5
    pairs = {"i": np.array([0, 1, 2]), "j": np.array([1, 2, 3]),
             "overlap": np.array([3 * eps * r, 1.0 * eps * r, 2.5 * eps * r])}  # gamma/(2R): 1.5, 0.5, 1.25 eps
    # gamma_w/(2R): 1.5 eps counts; 0.75 eps does not (it would at gamma_w/R > eps).
    walls = {"particle": np.array([0, 3]), "overlap": np.array([3 * eps * r, 1.5 * eps * r])}
    assert contacts_per_particle(radii, pairs, walls, eps) == pytest.approx((2 * 2 + 1) / 4)
    assert np.isnan(contacts_per_particle(np.zeros(0), pairs, walls, eps))
