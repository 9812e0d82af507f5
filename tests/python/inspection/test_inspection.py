"""compacta.inspection: the doctests of its modules, and checks of the views against the raw recording."""
import doctest
import importlib

import numpy as np
import pytest

from synthetic_recording import make_compaction

import compacta

DOCTEST_MODULES = ["compacta.inspection.state", "compacta.inspection.summary", "compacta.inspection.views",
                   "compacta.render"]


@pytest.mark.parametrize("name", DOCTEST_MODULES)
def test_doctests(name):
    if name.endswith("summary") and compacta._compacta is None:
        pytest.skip("the Scene doctest needs the compiled module")
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


@pytest.fixture(scope="module")
def rec(tmp_path_factory):
    path = make_compaction(str(tmp_path_factory.mktemp("insp") / "run.h5"), n_records=6)
    with compacta.open(path) as r:
        yield r


def test_views_match_the_recording(rec):
    k = len(rec) - 1
    s = rec[k]
    raw = rec.pair_contacts(k)
    np.testing.assert_array_equal(s.pairs.force, raw["force"])
    np.testing.assert_array_equal(s.particles.position, rec.positions(k))
    np.testing.assert_array_equal(s.walls.particle, rec.wall_contacts(k)["particle"])
    # per-particle sums by a plain loop
    force_sum = np.zeros(s.n)
    for i, j, f in zip(raw["i"], raw["j"], raw["force"]):
        force_sum[i] += f
        force_sum[j] += f
    for p, f in zip(rec.wall_contacts(k)["particle"], rec.wall_contacts(k)["force"]):
        force_sum[p] += f
    np.testing.assert_allclose(s.particles.force_sum, force_sum)
    assert s.particles.contacts.sum() == 2 * s.nonzero_pairs.sum() + s.nonzero_walls.sum()


def test_selections_reuse_stats_coordination(rec):
    from compacta.stats import coordination
    s = rec[-1]
    gap = 4.0 * rec.radii.mean()
    obs = rec.observables
    expected = coordination.coordination(rec.positions(-1), rec.radii, rec.pair_contacts(-1),
                                         rec.wall_contacts(-1), rec.parameters["die_radius"],
                                         obs["lower_punch_z"][-1], obs["upper_punch_z"][-1], 5e-5, gap)
    assert int(s.bulk.sum()) == expected.n_bulk
    assert s.n_rattlers == expected.n_rattlers
    assert s.z_bulk == pytest.approx(expected.z)
    strong = s.pairs[s.strong]
    assert len(strong) > 0 and strong.force.min() > s.pairs[s.pairs.nonzero].force.mean()


def test_at_and_indexing(rec):
    rho = rec.observables["density"]
    assert rec.at(rho=rho[2] + 1e-6).record == 2
    assert rec.at(step=int(rec.steps[3])).record == 3
    assert rec[-1].record == len(rec) - 1
    assert [s.record for s in rec[1:3]] == [1, 2]
    with pytest.raises(ValueError, match="exactly one"):
        rec.at()
    with pytest.raises(KeyError, match="not recorded"):
        rec.at(step=-5)
    with pytest.raises(IndexError, match="out of range"):
        rec[len(rec)]
    with pytest.raises(IndexError, match="boolean selection"):
        rec[-1].particles[np.ones(3, bool)]


def test_summary_names_what_matters(rec):
    text = repr(rec)
    assert f"N = {rec.n_particles}" in text and "lower_punch (plane)" in text and "jammed from record" in text
    assert "bulk Z =" in repr(rec[-1])


def test_recording_without_contacts_gives_positions(tmp_path):
    from synthetic_recording import empty_pairs, empty_walls, write_recording
    positions = np.array([[0.0, 0.0, 1e-3], [0.0, 0.0, 2e-3]])
    records = [{"step": 0, "positions": positions, "pairs": empty_pairs(), "walls": empty_walls(),
                "observables": {"density": 0.5, "lower_punch_z": 0.0, "upper_punch_z": 3e-3}}]
    path = str(tmp_path / "bare.h5")
    write_recording(path, [5e-4, 5e-4], records, {"law": "hertz", "die_radius": 2e-3},
                    omit=("contacts/pair", "contacts/wall"))
    with compacta.open(path) as rec:
        s = rec[0]
        assert len(s.pairs) == 0 and len(s.walls) == 0 and s.particles.contacts.tolist() == [0, 0]
        assert "force" in dir(s.pairs)
