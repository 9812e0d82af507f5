"""Structure statistics (compacta.stats.structure) on lattices and random packings with known values."""
import numpy as np
import pytest

from compacta.stats import lattices, structure

# Steinhardt invariants of the perfect lattices (Mickel et al., J. Chem. Phys. 138, 044501 (2013)):
REFERENCE = {
    "fcc": (lattices.fcc_lattice, 1.2, 12, {"q4": 0.19094, "q6": 0.57452, "w6": -0.01316}),
    "hcp": (lattices.hcp_lattice, 1.2, 12, {"q4": 0.09722, "q6": 0.48476, "w6": -0.01244}),
    "bcc8": (lattices.bcc_lattice, 1.05, 8, {"q4": 0.50918, "q6": 0.62854, "w6": 0.01316}),
    "bcc14": (lattices.bcc_lattice, 1.2, 14, {"q4": 0.03637, "q6": 0.51069, "w6": 0.01316}),
}


def test_wigner_3j_known_values():
    assert structure.wigner_3j(1, 1, 0, 0, 0, 0) == pytest.approx(-1 / np.sqrt(3), abs=1e-15)
    assert structure.wigner_3j(2, 2, 2, 0, 0, 0) == pytest.approx(-np.sqrt(2 / 35), abs=1e-15)
    assert structure.wigner_3j(1, 1, 1, 1, -1, 0) == pytest.approx(1 / np.sqrt(6), abs=1e-15)
    assert structure.wigner_3j(6, 6, 6, 1, 1, 1) == 0.0            # m1 + m2 + m3 != 0
    # orthogonality: sum over m1, m2 of (l l l; m1 m2 m3)^2 = 1/(2l+1) for each m3
    for m3 in (-4, 0, 3):
        total = sum(structure.wigner_3j(6, 6, 6, m1, -m1 - m3, m3) ** 2 for m1 in range(-6, 7)
                    if abs(m1 + m3) <= 6)
        assert total == pytest.approx(1 / 13, rel=1e-12)


def test_wigner_3j_matches_sympy():
    wigner = pytest.importorskip("sympy.physics.wigner")
    for m1 in range(-6, 7):
        for m2 in range(-6, 7):
            if abs(m1 + m2) <= 6:
                assert structure.wigner_3j(6, 6, 6, m1, m2, -m1 - m2) == pytest.approx(
                    float(wigner.wigner_3j(6, 6, 6, m1, m2, -m1 - m2)), abs=1e-14)


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_perfect_lattices_give_their_invariants_and_are_crystalline(name):
    make, cutoff, n_neighbours, expected = REFERENCE[name]
    positions, box = make(4, 1.0)
    bonds = structure.cutoff_neighbours(positions, 0.5, cutoff, box)
    assert np.all(bonds.counts == n_neighbours)
    order = structure.bond_order(bonds)
    for key, value in expected.items():
        assert np.allclose(order[key], value, atol=6e-6), key
    # every particle of a perfect lattice has the same environment (HCP: up to inversion, which
    # leaves even-l harmonics unchanged), so the averaged invariants equal the plain ones
    for key in ("q4", "q6", "w6"):
        assert np.allclose(order[key + "bar"], order[key], atol=1e-10)
    assert structure.crystalline(order["q6m"], bonds).all()


def test_summary_on_periodic_lattices_classifies_them():
    for name, make in (("fcc", lattices.fcc_lattice), ("hcp", lattices.hcp_lattice), ("bcc", lattices.bcc_lattice)):
        positions, box = make(4, 1.0)
        rng = np.random.default_rng(3)
        positions = positions + rng.normal(0.0, 0.02, positions.shape)       # a little thermal noise
        s = structure.summary(positions, 0.5, box=box)
        assert s["n_bulk"] == len(positions)
        assert s["crystalline_fraction_bulk"] == 1.0
        assert s["lattice_fraction_bulk"][name] == 1.0


def test_periodic_images_are_used():
    positions, box = lattices.fcc_lattice(4, 1.0)
    shifted = np.mod(positions + 0.37 * box, box)        # the lattice straddles the cell faces
    periodic = structure.summary(shifted, 0.5, box=box)
    assert periodic["q6_mean"] == pytest.approx(0.57452, abs=1e-5)
    assert periodic["crystalline_fraction"] == 1.0
    open_cell = structure.summary(shifted, 0.5)          # no box: particles at the faces lose neighbours
    assert open_cell["mean_neighbours_bulk"] < 11.0


def test_poisson_points_have_the_ideal_gas_q6_and_g_of_r():
    # For independent isotropic bond directions, E[q_l^2 | N_b] = 1/N_b exactly.
    rng = np.random.default_rng(11)
    box = np.full(3, 20.0)
    positions = lattices.poisson_points(8000, box, rng)
    bonds = structure.cutoff_neighbours(positions, 0.5, 1.2, box)
    order = structure.bond_order(bonds)
    have = bonds.counts > 0
    q6_squared = order["q6"][have] ** 2
    expected = np.mean(1.0 / bonds.counts[have])
    assert abs(q6_squared.mean() - expected) < 4 * q6_squared.std() / np.sqrt(have.sum())
    s = structure.summary(positions, 0.5, box=box)
    assert s["crystalline_fraction"] < 0.005
    g = s["g_r"]["g"]
    r = s["g_r"]["r"]
    far = r > 0.5
    assert abs(g[far].mean() - 1.0) < 0.02


def test_random_sequential_addition_is_not_crystalline():
    rng = np.random.default_rng(5)
    box = np.full(3, 12.0)
    positions = lattices.random_sequential_addition(1000, 1.0, box, rng)     # volume fraction 0.30
    d = positions[:, None, :] - positions[None, :, :]
    d -= box * np.round(d / box)
    distance = np.linalg.norm(d, axis=2) + np.eye(len(positions)) * 10
    assert distance.min() >= 1.0                                             # hard spheres
    s = structure.summary(positions, 0.5, box=box)
    assert s["crystalline_fraction"] < 0.01
    assert np.all(s["g_r"]["g"][s["g_r"]["r"] < 0.99] == 0.0)               # no pair closer than d


def test_fcc_g_of_r_peaks_at_the_lattice_shells():
    positions, box = lattices.fcc_lattice(6, 1.0)
    rng = np.random.default_rng(2)
    positions = positions + rng.normal(0.0, 0.01, positions.shape)
    s = structure.summary(positions, 0.5, box=box, gr_max=2.1, gr_bin=0.01)
    r, g = s["g_r"]["r"], s["g_r"]["g"]
    peaks = r[1:-1][(g[1:-1] > g[:-2]) & (g[1:-1] >= g[2:]) & (g[1:-1] > 3.0)]
    assert np.allclose(peaks, [1.0, np.sqrt(2), np.sqrt(3), 2.0], atol=0.015)
    # the coordination number from g: 12 neighbours in the first shell
    n = len(positions) / np.prod(box)
    first = r < 1.2
    shell = 4 * np.pi * r[first] ** 2 * 0.01
    assert np.sum(g[first] * shell) * n == pytest.approx(12.0, abs=0.05)


def rotated_fcc_block(n_cells, spacing=1.0):
    """An FCC block with a (111) axis along z (close-packed layers stacked along z), not periodic."""
    positions, _ = lattices.fcc_lattice(n_cells, spacing)
    axis = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)
    x = np.array([1.0, -1.0, 0.0]) / np.sqrt(2.0)
    y = np.cross(axis, x)
    return positions @ np.stack([x, y, axis]).T


def test_layered_bonds_of_stacked_close_packed_layers_and_of_isotropic_bonds():
    positions = rotated_fcc_block(5)
    bonds = structure.cutoff_neighbours(positions, 0.5, 1.2)
    layered = structure.layered_bond_fraction(bonds.vectors)
    assert layered["fraction"] == 1.0
    rng = np.random.default_rng(4)
    isotropic = structure.layered_bond_fraction(rng.normal(size=(200000, 3)))
    assert isotropic["isotropic"] == pytest.approx(0.2253, abs=2e-4)        # the "about 22 %"
    assert isotropic["fraction"] == pytest.approx(isotropic["isotropic"], abs=0.003)
    # cube-oriented FCC: 4 of 12 bonds in the plane, 8 at 45 degrees (outside both bands)
    cube, _ = lattices.fcc_lattice(5, 1.0)
    assert structure.layered_bond_fraction(structure.cutoff_neighbours(cube, 0.5).vectors)["fraction"] == \
        pytest.approx(1 / 3, abs=0.02)


def die_with_fcc(radius=0.5):
    """FCC (cube axes along z, (100) planes a/2 apart) cut to a cylinder, first plane at R from the lower
    punch: a crystal between two punches and inside a die wall."""
    positions, _ = lattices.fcc_lattice(14, 2 * radius)
    positions -= positions.mean(axis=0)
    positions[:, 2] -= positions[:, 2].min()
    die_radius = 8.0
    keep = np.hypot(positions[:, 0], positions[:, 1]) <= die_radius - radius
    positions = positions[keep]
    walls = {"die_radius": die_radius, "lower_z": -radius, "upper_z": positions[:, 2].max() + radius}
    return positions, walls


def test_layering_profile_finds_the_planes_of_a_lattice_between_punches():
    positions, walls = die_with_fcc()
    contacts = structure.cutoff_neighbours(positions, 0.5, 1.05)
    s = structure.summary(positions, 0.5, walls=walls, contacts=(contacts.i, contacts.j))
    assert 0 < s["n_bulk"] < len(positions)
    assert s["crystalline_fraction_bulk"] == 1.0
    assert s["lattice_fraction_bulk"]["fcc"] == 1.0
    profile = s["layering"]["lower_punch"]
    plane_spacing = np.sqrt(2) / 2 / 0.5                       # a/2 in radii
    distance, density = profile["distance"], profile["density"]
    planes = 1.0 + plane_spacing * np.arange(6)
    for plane in planes:
        near = np.abs(distance - plane) < 0.06           # the plane falls on a bin edge
        assert density[near].max() > 5.0
    between = np.min(np.abs(distance[:, None] - planes[None, :]), axis=1) > 0.2
    between &= distance < planes[-1]
    assert np.all(density[between] == 0.0)
    assert profile["contrast"] > 10 * profile["noise"]
    # the cube-oriented crystal has 1/3 layered bonds, far above the isotropic 22 %
    assert s["layered_bond_fraction"] == pytest.approx(1 / 3, abs=0.01)


def test_near_wall_particles_are_reported_apart():
    positions, walls = die_with_fcc()
    s = structure.summary(positions, 0.5, walls=walls, per_particle=True)
    bulk = s["per_particle"]["bulk"]
    assert np.isclose(s["crystalline_fraction_wall"], s["per_particle"]["crystalline"][~bulk].mean())
    assert s["crystalline_fraction_wall"] < 1.0                # surfaces of the block lose solid bonds
    assert s["crystalline_fraction"] == pytest.approx(s["per_particle"]["crystalline"].mean())


def test_polydisperse_cutoff_scales_with_the_pair_radii():
    positions = np.array([[0.0, 0.0, 0.0], [1.1, 0.0, 0.0]])
    assert structure.cutoff_neighbours(positions, [0.5, 0.5], 1.2).i.size == 1
    assert structure.cutoff_neighbours(positions, [0.4, 0.4], 1.2).i.size == 0
    assert structure.cutoff_neighbours(positions, [0.4, 0.6], 1.2).i.size == 1


def test_bad_input_is_a_clear_error():
    positions, box = lattices.fcc_lattice(2, 1.0)
    with pytest.raises(ValueError, match="shape"):
        structure.summary(positions[:, :2], 0.5)
    with pytest.raises(ValueError, match="radii"):
        structure.summary(positions, np.ones(3))
    with pytest.raises(ValueError, match="not both"):
        structure.summary(positions, 0.5, box=box, walls={"die_radius": 1, "lower_z": 0, "upper_z": 1})
    with pytest.raises(ValueError, match="contacts"):
        structure.summary(positions, 0.5, neighbours="contacts")
    with pytest.raises(ValueError, match="half the periodic box"):
        structure.cutoff_neighbours(positions, 0.5, 1.2, box=[2.0, 2.0, 2.0])
    with pytest.raises(ValueError, match="NaN"):
        structure.summary(np.full((4, 3), np.nan), 0.5)


def test_axial_stacking_tells_hcp_from_fcc_layers():
    fcc = rotated_fcc_block(6)
    bonds = structure.cutoff_neighbours(fcc, 0.5, 1.2)
    interior = bonds.counts == 12
    result = structure.axial_stacking(bonds, interior)
    assert result["n"] == interior.sum() > 0 and result["fcc_like"] == 1.0
    hcp, box = lattices.hcp_lattice(4, 1.0)
    result = structure.axial_stacking(structure.cutoff_neighbours(hcp, 0.5, 1.2, box), np.ones(len(hcp), bool))
    assert result["n"] == len(hcp) and result["hcp_like"] == 1.0
    # cube-oriented FCC has no bonds within 6 degrees of 35.26 (its are at 45 and 90): nothing to classify
    cube, box = lattices.fcc_lattice(4, 1.0)
    result = structure.axial_stacking(structure.cutoff_neighbours(cube, 0.5, 1.2, box), np.ones(len(cube), bool))
    assert result["n"] == 0
