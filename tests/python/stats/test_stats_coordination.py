"""Coordination counts, bulk selection, eps_tol and rattlers on small hand-built configurations."""
import numpy as np
import pytest

import synthetic_recording as sr
from compacta.analysis import analyze
from compacta.stats import coordination as co

R = 1.0
EPS = 5e-5


def pairs(i, j, ratio):
    """Pair contacts whose overlap / (2R) is `ratio`."""
    i = np.asarray(i)
    n = i.size
    return {"i": i, "j": np.asarray(j), "overlap": np.asarray(ratio, float) * 2 * R * np.ones(n),
            "force": np.ones(n), "contact_radius": np.ones(n), "normal": np.tile([0, 0, 1.0], (n, 1))}


def walls(particle, overlap_ratio, wall=0):
    p = np.asarray(particle)
    n = p.size
    overlap = np.asarray(overlap_ratio, float) * 2 * R * np.ones(n)
    return {"particle": p, "wall": np.full(n, wall), "delta": overlap / 2, "overlap": overlap,
            "force": np.ones(n), "contact_radius": np.ones(n), "normal": np.tile([0, 0, 1.0], (n, 1))}


def test_bulk_selection_uses_gap_from_die_and_both_punches():
    positions = np.array([[0, 0, 20],       # centre of the die: bulk
                          [16, 0, 20],      # R_D - r_perp = 4 = gap exactly: bulk
                          [0, 16.5, 20],    # 3.5 from the die wall: not bulk
                          [0, 0, 3.9],      # 3.9 above the lower punch: not bulk
                          [0, 0, 36.1],     # 3.9 below the upper punch: not bulk
                          [0, 0, 4.0]])     # exactly gap above the lower punch: bulk
    mask = co.bulk_mask(positions, die_radius=20.0, lower_z=0.0, upper_z=40.0, gap=4.0)
    assert mask.tolist() == [True, True, False, False, False, True]
    # no die: only the punches matter
    assert co.bulk_mask(positions, 0.0, 0.0, 40.0, 4.0).tolist() == [True, True, True, False, False, True]


def test_eps_tol_on_pairs_and_on_the_wall_overlap_column():
    radii = np.full(3, R)
    p = pairs([0, 0], [1, 2], [4.9e-5, 5.1e-5])
    assert co.nonzero_pairs(p, radii, EPS).tolist() == [False, True]
    # wall: overlap = gamma_w = 2 delta; overlap/(2R) = 6e-5 counts although delta/(2R) = 3e-5 would not
    w = walls([0, 1], [6e-5, 4e-5])
    assert co.nonzero_walls(w, radii, EPS).tolist() == [True, False]
    # a larger tolerance removes them
    assert not co.nonzero_pairs(p, radii, 1e-4).any()


def k5_with_dangling_pair():
    """Particles 0-4 form a complete graph (4 contacts each); 5 touches 0, 1, 2 and 6; 6 touches only 5.
    Rattler removal takes 6 (1 contact), then 5 (left with 3), and stops: 0-4 keep 4 each."""
    i, j = [], []
    for a in range(5):
        for b in range(a + 1, 5):
            i.append(a)
            j.append(b)
    i += [0, 1, 2, 5]
    j += [5, 5, 5, 6]
    return np.array(i), np.array(j)


def test_rattlers_are_removed_iteratively():
    i, j = k5_with_dangling_pair()
    active, counts = co.non_rattlers(7, i, j, np.zeros(0, int))
    assert active.tolist() == [True] * 5 + [False, False]
    assert counts[:5].tolist() == [4, 4, 4, 4, 4]
    # one wall contact on 6 is not enough to keep it (2 contacts), nor 5 (4 -> 3 after 6 goes)... with
    # three wall contacts on 6 it has 4 contacts and keeps 5 too
    active, _ = co.non_rattlers(7, i, j, np.array([6, 6, 6]))
    assert active.all()


def test_coordination_means_over_bulk_with_and_without_rattlers():
    i, j = k5_with_dangling_pair()
    radii = np.full(8, R)
    positions = np.array([[0, 0, 20.0]] * 7 + [[0, 0, 1.0]])     # particle 7 next to the lower punch
    p = pairs(i, j, np.full(i.size, 1e-3))
    # a sub-threshold pair that must not count, and a wall contact of the non-bulk particle 7
    p = {k: np.concatenate([p[k], pairs([3], [4], [1e-6])[k]]) for k in p}
    w = walls([7], [1e-3])
    c = co.coordination(positions, radii, p, w, die_radius=20.0, lower_z=0.0, upper_z=40.0, eps_tol=EPS, gap=4.0)
    assert c.n_bulk == 7
    assert c.z == pytest.approx((5 * 3 + 4 * 2 + 4 + 1) / 7)
    assert c.n_bulk_non_rattlers == 5
    assert c.z_non_rattlers == pytest.approx(4.0)
    assert c.n_rattlers == 3                     # 5, 6 and 7 (one wall contact)
    assert c.n_pp_nonzero == i.size
    assert c.n_pw_nonzero == 1


def test_coordination_through_a_recording(tmp_path):
    """The driver reads punch heights and die radius from the file and counts the same way."""
    i, j = k5_with_dangling_pair()
    radii = np.full(8, R)
    positions = np.array([[0, 0, 20.0]] * 7 + [[0, 0, 1.0]])
    record = {"step": 0, "positions": positions, "pairs": pairs(i, j, np.full(i.size, 1e-3)),
              "walls": walls([7], [1e-3]),
              "observables": {"density": 0.6, "sigma_upper": 1.0, "sigma_lower": 1.0, "die_pressure": 0.5,
                              "upper_punch_z": 40.0, "lower_punch_z": 0.0, "jammed": 1.0}}
    path = tmp_path / "hand.h5"
    sr.write_recording(path, radii, [record], {"law": "hertz", "youngs_modulus": 210e9, "poisson_ratio": 0.3, "die_radius": 20.0, "die_wall": "flat"})
    steps = analyze(path, states=[]).json["steps"]
    assert steps["Z"] == [pytest.approx(4.0)]
    assert steps["Z_non_rattlers"] == [pytest.approx(4.0)]
    assert steps["n_bulk"] == [7] and steps["n_rattlers"] == [3]
    # with a gap of 21 radii no particle is in the bulk: Z is undetermined (null), not 0
    steps = analyze(path, states=[], gap_in_radii=21.0).json["steps"]
    assert steps["Z"] == [None] and steps["n_bulk"] == [0]


def ring(n: int, reach: int):
    """Each particle touches the next `reach` ones around a ring: 2 reach contacts each, n reach in all."""
    i = np.repeat(np.arange(n), reach)
    j = (i + np.tile(np.arange(1, reach + 1), n)) % n
    return i, j


def test_isostatic_ratio_counts_contacts_against_force_balance_equations():
    # Z = 6 everywhere is isostatic (ratio 1), Z = 12 (an fcc crystal's count) twice that
    for reach, expected in ((3, 1.0), (6, 2.0)):
        i, j = ring(40, reach)
        assert co.isostatic_ratio(40, i, j, []) == pytest.approx(expected)
    # a particle held by 3 contacts is a rattler: it and its contacts leave, the ring's ratio stays 1
    i, j = ring(40, 3)
    i, j = np.append(i, [40, 40, 40]), np.append(j, [0, 10, 20])
    assert co.isostatic_ratio(41, i, j, []) == pytest.approx(1.0)
    # with two wall contacts it has 4 and stays: 5 contacts more (3 pairs, 2 walls) for 3 equations more
    assert co.isostatic_ratio(41, i, j, [40, 40]) == pytest.approx((120 + 5) / (3 * 41))
    # a network of rattlers only leaves nothing to count
    assert np.isnan(co.isostatic_ratio(4, [0, 1, 2], [1, 2, 3], []))


def test_the_force_network_counts_the_contacts_below_eps_tol(tmp_path):
    """Z_network and isostatic_ratio_network count at the solvers' force threshold (NETWORK_EPS): a ring of
    Z = 6 whose contacts are all between NETWORK_EPS and eps_tol is isostatic there and collapses at eps_tol."""
    n = 40
    i, j = ring(n, 3)
    angles = 2 * np.pi * np.arange(n) / n
    positions = np.column_stack([5 * np.cos(angles), 5 * np.sin(angles), np.full(n, 20.0)])
    record = {"step": 0, "positions": positions, "pairs": pairs(i, j, np.full(i.size, 1e-6)),
              "walls": walls([], []),
              "observables": {"density": 0.6, "sigma_upper": 1.0, "sigma_lower": 1.0, "die_pressure": 0.5,
                              "upper_punch_z": 40.0, "lower_punch_z": 0.0, "jammed": 1.0}}
    path = tmp_path / "ring.h5"
    sr.write_recording(path, np.full(n, R), [record], {"law": "hertz", "youngs_modulus": 210e9,
                                                       "poisson_ratio": 0.3, "die_radius": 20.0, "die_wall": "flat"})
    assert co.NETWORK_EPS < 1e-6 < co.DEFAULT_EPS_TOL
    result = analyze(path, states=[]).json
    steps = result["steps"]
    assert steps["Z_non_rattlers"] == [None] and steps["n_rattlers"] == [n]       # nothing left at eps_tol
    assert steps["Z_network"] == [pytest.approx(6.0)]
    assert steps["isostatic_ratio_network"] == [pytest.approx(1.0)]
    # no loaded state (no pair contact above eps_tol): nothing to report at the onset
    assert result["jamming"]["network_at_onset"] is None
    # at eps_tol = 1e-7 the same ring carries load: its first loaded state is that record
    result = analyze(path, states=[], eps_tol=1e-7).json
    assert result["jamming"]["network_at_onset"] == {"eps": co.NETWORK_EPS, "record": 0, "rho": 0.6,
                                                     "Z": pytest.approx(6.0), "isostatic_ratio": pytest.approx(1.0)}
