"""compacta.stats.laguerre: the Poisson-Voronoi volume distribution (k = 5.586), the union of two overlapping
spheres by hand, the tiling of a recorded state through State, the k-Gamma fit, profiles and bad input."""
import math
import os
import sys

import numpy as np
import pytest

import compacta
from compacta.stats import laguerre

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # synthetic_recording
from synthetic_recording import make_compaction  # noqa: E402


def random_in_die(rng, n, radius, height):
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    t = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([r * np.cos(t), r * np.sin(t), rng.uniform(0, height, n)])


def poisson_voronoi_k(n, seed):
    """k of the interior cells of n Poisson points (radius 0) in a die of radius = height / 2."""
    rng = np.random.default_rng(seed)
    radius, height = 1.0, 2.0
    p = random_in_die(rng, n, radius, height)
    cells = laguerre.LaguerreCells().compute(positions=p, radii=np.zeros(n), die_radius=radius, lower_z=0.0,
                                            upper_z=height)
    assert abs(cells.volume.sum() / cells.die_volume - 1) < 1e-9
    spacing = (cells.die_volume / n) ** (1 / 3)
    # a cell depends on points within a few spacings: generators 4 spacings from every wall give typical cells
    far = ((np.hypot(p[:, 0], p[:, 1]) < radius - 4 * spacing) & (p[:, 2] > 4 * spacing)
           & (p[:, 2] < height - 4 * spacing))
    assert not cells.wall_area[far].any()
    return laguerre.fit_kgamma(cells.volume[far], 0.0), int(far.sum())


def test_poisson_voronoi_small():
    fit, n = poisson_voronoi_k(20_000, seed=1)
    # relative standard error of k from ~8000 cells: sqrt((2 + 6/k) / n) ~ 2 %, so 6 % is 3 sigma
    assert n > 7000
    assert fit["k_moments"] == pytest.approx(laguerre.POISSON_VORONOI_K, rel=0.06)


def test_poisson_voronoi_1e5_points():
    """The issue's check: k within 2 % of 5.586 on 1e5 points, in the die (~60 000 interior cells: 3 sigma
    ~ 2 %) and in a periodic cell (every cell typical)."""
    fit, n = poisson_voronoi_k(100_000, seed=2)
    assert n > 45_000
    assert fit["k_moments"] == pytest.approx(laguerre.POISSON_VORONOI_K, rel=0.02)
    rng = np.random.default_rng(3)
    box = np.array([1.0, 2.0, 1.5])
    cells = laguerre.LaguerreCells().compute(positions=rng.uniform(0, 1, (100_000, 3)) * box,
                                            radii=np.zeros(100_000), box=box)
    assert cells.volume.sum() == pytest.approx(box.prod(), rel=1e-9)
    periodic = laguerre.fit_kgamma(cells.volume, 0.0)
    assert periodic["k_moments"] == pytest.approx(laguerre.POISSON_VORONOI_K, rel=0.02)
    # the Poisson-Voronoi volume is close to, not exactly, a Gamma: the maximum-likelihood shape agrees to 3 %
    assert fit["k_mle"] == pytest.approx(laguerre.POISSON_VORONOI_K, rel=0.03)
    assert fit["ks_statistic"] < 0.01


def test_two_overlapping_spheres_make_their_union():
    """In a power diagram each sphere inside its own cell adds up to the union: 2 V - lens."""
    r, d = 1.0, 1.6
    p = np.array([[0.0, 0.0, 2.0], [0.0, 0.0, 2.0 + d]])
    cells = laguerre.LaguerreCells().compute(positions=p, radii=np.full(2, r), die_radius=3.0, lower_z=0.0,
                                            upper_z=6.0)
    lens = math.pi * (2 * r - d) ** 2 * (d + 4 * r) / 12
    sphere = 4 / 3 * math.pi * r ** 3
    assert cells.ball_volume.sum() == pytest.approx(2 * sphere - lens, rel=1e-12)
    assert cells.displaced_volume == pytest.approx(np.full(2, lens / 2), rel=1e-11)
    assert cells.neighbours["i"].tolist() == [0] and cells.neighbours["j"].tolist() == [1]
    area = 0.5 * 1024 * 9.0 * math.sin(2 * math.pi / 1024)  # the faceted die's cross-section
    assert cells.neighbours["area"][0] == pytest.approx(area, rel=1e-12)
    assert cells.wall_area[0, 0] == pytest.approx(area, rel=1e-12)  # cell 0 stands on the lower punch
    assert not cells.violates.any()


def test_violation_is_sphere_larger_than_cell():
    """Displaced > free exactly when the sphere's nominal volume exceeds its cell's."""
    rng = np.random.default_rng(4)
    n = 400
    p = random_in_die(rng, n, 1.0, 1.0)
    radius = np.cbrt(1.1 * math.pi / n / (4 / 3 * math.pi))  # nominal density 1.1
    cells = laguerre.LaguerreCells().compute(positions=p, radii=np.full(n, radius), die_radius=1.0,
                                            lower_z=0.0, upper_z=1.0)
    expected = cells.sphere_volume > cells.volume
    assert 0 < cells.violates.sum() < n
    assert (cells.violates == expected).all()
    assert np.all(cells.local_density[~cells.hidden] <= 1 + 1e-12)


def test_state_cells_tile_the_die(tmp_path):
    path = make_compaction(str(tmp_path / "run.h5"), n_records=3, height_radii=12.0)
    with compacta.open(path) as rec:
        s = rec[-1]
        volume = s.particles.cell_volume
        assert volume.shape == (s.n,)
        assert volume.sum() == pytest.approx(s.laguerre.die_volume, rel=1e-9)
        phi = s.particles.local_density
        assert np.all((phi > 0) & (phi <= 1 + 1e-12))
        assert s.particles[s.bulk].local_density.size == int(s.bulk.sum())
        block = laguerre.summary(s.laguerre, bulk=s.bulk)
        assert abs(block["tiling_error"]) < 1e-9
        assert block["local_density"]["bulk"]["n"] + block["local_density"]["near_wall"]["n"] == s.n
        axial = block["profiles"]["axial"]
        assert sum(axial["cells"]) == s.n


def test_zones_of_a_simple_cubic_crystal_are_its_density():
    """Every cell of a periodic simple cubic crystal is a cube of the lattice constant a: both zones have the
    crystal's density 4/3 pi R^3 / a^3, and the bulk's share is its share of the spheres."""
    a, radius, k = 1.0, 0.45, 4
    grid = (np.indices((k, k, k)).reshape(3, -1).T + 0.5) * a
    cells = laguerre.LaguerreCells().compute(positions=grid, radii=np.full(k ** 3, radius), box=(k * a,) * 3)
    bulk = grid[:, 2] < a                       # one layer of 16 of the 64 spheres
    z = laguerre.zones(cells, bulk)
    density = 4 / 3 * math.pi * radius ** 3 / a ** 3
    assert z["bulk_share"] == pytest.approx(0.25, rel=1e-12)
    assert z["bulk_density"] == pytest.approx(density, rel=1e-12)
    assert z["wall_density"] == pytest.approx(density, rel=1e-12)
    assert laguerre.zones(cells, np.ones(k ** 3, bool))["wall_density"] is None


def test_zones_split_a_die_state_exactly(tmp_path):
    """In a die the two zones recombine to the nominal density of the faceted die, which is the recording's rho
    up to the facets' shortfall of the cylinder (6.3e-6 at 1024 sides). The synthetic centres keep a radius
    clear of the walls, so the wall zone is the looser."""
    path = make_compaction(str(tmp_path / "run.h5"), n_records=3)     # 24 radii high: a bulk at rho = 0.85
    with compacta.open(path) as rec:
        s = rec[-1]
        z = laguerre.summary(s.laguerre, bulk=s.bulk)["zones"]
        cells = s.laguerre
        nominal = cells.sphere_volume.sum() / cells.volume.sum()
        assert z["bulk_share"] * z["bulk_density"] + (1 - z["bulk_share"]) * z["wall_density"] == \
            pytest.approx(nominal, rel=1e-12)
        assert nominal == pytest.approx(s.rho, rel=1e-5)
        assert 0 < z["bulk_share"] < 1
        assert z["wall_density"] < z["bulk_density"]


def test_wall_area_columns_are_the_punches_and_the_die_wall():
    """wall_area's columns, by the compiled module's wall labels: the cells on each punch cover its faceted disc,
    those on the die wall the faceted side."""
    rng = np.random.default_rng(3)
    facets, height = 64, 2.0
    cells = laguerre.LaguerreCells(facets=facets).compute(positions=random_in_die(rng, 400, 0.95, height),
                                                          radii=np.full(400, 0.05), die_radius=1.0, lower_z=0.0,
                                                          upper_z=height)
    disc = 0.5 * facets * math.sin(2 * math.pi / facets)
    side = facets * 2 * math.sin(math.pi / facets) * height
    np.testing.assert_allclose(cells.wall_area.sum(axis=0), [disc, disc, side], rtol=1e-9)


def test_headline_takes_its_figures_from_the_block(tmp_path):
    """The one source of the figures that compacta analyze prints and the campaign summary keeps."""
    path = make_compaction(str(tmp_path / "run.h5"), n_records=3, height_radii=12.0)
    with compacta.open(path) as rec:
        s = rec[-1]
        block = {"record": s.record, "rho": s.rho, **laguerre.summary(s.laguerre, bulk=s.bulk)}
    row = laguerre.headline(block)
    fit = block["volume_fit"]["free_v_min"]
    assert row == {"record": s.record, "rho": s.rho, "solid_fraction": block["solid_fraction"],
                   "local_density_bulk": block["local_density"]["bulk"]["mean"],
                   "local_density_near_wall": block["local_density"]["near_wall"]["mean"],
                   "bulk_share": block["zones"]["bulk_share"], "bulk_density": block["zones"]["bulk_density"],
                   "wall_density": block["zones"]["wall_density"],
                   "violating_fraction": block["local_law"]["violating_fraction"],
                   "k_free_v_min": fit.get("k_mle"), "k_free_v_min_ks": fit.get("ks_statistic"),
                   "pore_hole_median_over_R": block["pores"]["hole_radius_over_R"]["median"]}
    assert row["local_density_near_wall"] > 0 and row["solid_fraction"] > 0
    assert laguerre.headline({"record": 2, "rho": 0.6, "error": "no cells"}) == {"record": 2, "rho": 0.6,
                                                                                 "error": "no cells"}


def test_profiles_of_a_crystal_are_flat():
    """A simple cubic crystal of touching spheres filling a square-ish region: every bulk cell is a cube."""
    a = 1.0
    grid = np.arange(-3.5, 3.6, a)
    x, y, z = np.meshgrid(grid, grid, np.arange(0.5, 8.0, a), indexing="ij")
    p = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    p = p[np.hypot(p[:, 0], p[:, 1]) < 2.9]
    cells = laguerre.LaguerreCells().compute(positions=p, radii=np.full(len(p), 0.5), die_radius=3.0,
                                            lower_z=0.0, upper_z=8.0)
    inner = np.hypot(p[:, 0], p[:, 1]) < 1.9
    assert cells.volume[inner] == pytest.approx(np.ones(inner.sum()), rel=1e-12)
    assert cells.local_density[inner] == pytest.approx(np.full(inner.sum(), math.pi / 6), rel=1e-12)
    profile = laguerre.density_profiles(cells, bins=8)["axial"]["density"]
    assert np.allclose(profile, profile[0], rtol=1e-12)


def test_periodic_cells_tile_the_box_and_know_no_walls():
    rng = np.random.default_rng(6)
    box = (3.0, 4.0, 5.0)
    n = 500
    cells = laguerre.LaguerreCells().compute(positions=rng.uniform(-1, 6, (n, 3)), radii=rng.uniform(0.3, 0.5, n),
                                            box=box)
    assert cells.volume.sum() == pytest.approx(60.0, rel=1e-9)
    assert not cells.wall_area.any()
    block = laguerre.summary(cells)
    assert block["profiles"] is None and abs(block["tiling_error"]) < 1e-9
    with pytest.raises(ValueError, match="not both"):
        laguerre.LaguerreCells().compute(positions=np.zeros((1, 3)), radii=[0.1], box=box, die_radius=1.0)
    with pytest.raises(ValueError, match="positive and finite"):
        laguerre.LaguerreCells().compute(positions=np.zeros((1, 3)), radii=[0.1], box=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="periodic box"):
        laguerre.density_profiles(cells)


def test_threads_give_the_same_cells():
    """The cells are computed one by one: any thread count gives the same bits."""
    rng = np.random.default_rng(8)
    p = random_in_die(rng, 3000, 1.0, 1.0)
    args = dict(positions=p, radii=rng.uniform(0.02, 0.05, 3000), die_radius=1.0, lower_z=0.0, upper_z=1.0)
    one = laguerre.LaguerreCells().compute(**args)
    compacta.set_threads(2)
    try:
        two = laguerre.LaguerreCells().compute(**args)
    finally:
        compacta.set_threads(1)
    for name in ("volume", "ball_volume", "centroid", "pore_power"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))
    np.testing.assert_array_equal(one.neighbours["area"], two.neighbours["area"])


def test_a_state_without_a_die_says_so():
    from compacta.inspection.state import State
    s = State(np.zeros((1, 3)), [0.1], {}, {}, observables={}, wall_names=[], die_radius=0.0, lower_z=-1.0,
              upper_z=1.0, step=0)
    with pytest.raises(ValueError, match="need its die"):
        s.particles.local_density


def test_analysis_keeps_going_when_cells_cannot_be_made():
    from compacta import analysis

    outside = np.array([[2.0, 0.0, 0.5]])    # a state whose centre lies outside its die
    sample = analysis.StateSamples(record=0, rho=0.5)
    block = analysis._laguerre_state(outside, np.array([0.1]), {"die_radius": 1.0, "lower_z": 0.0, "upper_z": 1.0},
                                     np.zeros(1, bool), sample)
    assert "outside the die" in block["error"] and sample.laguerre is None


def test_kgamma_fit_recovers_a_gamma():
    rng = np.random.default_rng(5)
    v = 2.0 + rng.gamma(12.0, 1.0 / 12.0, 20_000)
    fit = laguerre.fit_kgamma(v, v_min=2.0)
    assert fit["k_moments"] == pytest.approx(12.0, rel=0.05)
    assert fit["k_mle"] == pytest.approx(12.0, rel=0.05)
    assert fit["ks_p_value"] > 0.01
    with pytest.raises(ValueError, match="exceed v_min"):
        laguerre.fit_kgamma(v, v_min=2.5)
    with pytest.raises(ValueError, match="at least 10"):
        laguerre.fit_kgamma(v[:5])


def test_bad_input_is_a_clear_error():
    cells = laguerre.LaguerreCells()
    with pytest.raises(ValueError, match="same centre"):
        cells.compute(positions=np.zeros((2, 3)) + 0.5, radii=np.ones(2) * 0.1, die_radius=1.0, lower_z=0.0,
                      upper_z=1.0)
    with pytest.raises(ValueError, match="outside the die"):
        cells.compute(positions=[[2.0, 0, 0.5]], radii=[0.1], die_radius=1.0, lower_z=0.0, upper_z=1.0)
    with pytest.raises(ValueError, match="die radius"):
        cells.compute(positions=[[0.0, 0, 0.5]], radii=[0.1], die_radius=float("nan"), lower_z=0.0, upper_z=1.0)
    with pytest.raises(ValueError, match="shape"):
        cells.compute(positions=[[0.0, 0.5]], radii=[0.1], die_radius=1.0, lower_z=0.0, upper_z=1.0)
    with pytest.raises(ValueError, match="needs a state or positions"):
        cells.compute()
    with pytest.raises(ValueError, match="facets"):
        laguerre.LaguerreCells(facets=4)
    with pytest.raises(RuntimeError, match="compute"):
        laguerre.LaguerreCells().local_density
