"""The compute objects of compacta.stats.compute on a real small compaction: each gives what the function it
wraps gives and what compacta.analysis reports for the same state, from a State and from its arrays alike;
results exist only after compute and cannot be written."""
import dataclasses

import numpy as np
import pytest

import compacta
from compacta import analysis, inspection, stats
from compacta.stats import compute, coordination, structure
from compacta.stats.lsq import FitError


def _same(a, b, where="result"):
    """Deep equality of the statistics' results: dicts, lists, Estimates and fits, arrays, NaN equal to NaN."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{where}: keys {sorted(a)} != {sorted(b)}"
        for key in a:
            _same(a[key], b[key], f"{where}[{key!r}]")
    elif dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{k}]")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, float) and isinstance(b, float) and np.isnan(a):
        assert np.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def run(small_compaction):
    """The recording, its last state (loaded, rho = 0.75) and compacta analyze's statistics of that state and of
    the fifth last (whose wall contact radii are fitted by the two-parameter limit)."""
    rec = compacta.open(small_compaction)
    k = len(rec) - 1
    result = analysis.analyze(small_compaction, states=[k - 4, k])
    yield {"rec": rec, "k": k, "state": rec[k], "result": result, "sample": result.states[1],
           "samples": result.states, "m": analysis.hardening_exponent(rec.parameters)}
    rec.close()


def _arrays(state) -> dict:
    """The keyword form of a State."""
    return {"positions": state.positions, "radii": state.radii, "pairs": state.pair_table,
            "walls": state.wall_table, "die_radius": state.die_radius, "lower_z": state.lower_z,
            "upper_z": state.upper_z}


def test_defaults_are_those_of_analyze_and_of_a_state():
    assert compute.DEFAULT_EPS_TOL == analysis.DEFAULT_EPS_TOL == inspection.DEFAULT_EPS_TOL
    assert compute.DEFAULT_GAP_IN_RADII == analysis.DEFAULT_GAP_IN_RADII == inspection.DEFAULT_GAP_IN_RADII
    assert compute.CONTACT_SETS == analysis.CONTACT_KINDS


def test_coordination_equals_the_analysis_curves(run):
    rec, curves = run["rec"], run["result"].curves
    records = list(range(0, len(rec), 20)) + [run["k"]]
    assert curves["loaded"][records].any() and not curves["loaded"][records].all()
    for k in records:
        c = stats.Coordination().compute(rec[k])
        for name, curve in (("z", "Z"), ("z_non_rattlers", "Z_non_rattlers"), ("n_bulk", "n_bulk"),
                            ("n_bulk_non_rattlers", "n_bulk_non_rattlers"), ("n_rattlers", "n_rattlers"),
                            ("n_pp_nonzero", "n_pp_nonzero"), ("n_pw_nonzero", "n_pw_nonzero")):
            _same(getattr(c, name), curves[curve][k].item(), f"record {k}: {name}")


def test_coordination_per_particle_equals_the_state(run):
    state = run["state"]
    c = stats.Coordination().compute(state)
    np.testing.assert_array_equal(c.contacts, state.particles.contacts)
    np.testing.assert_array_equal(c.bulk, state.bulk)
    np.testing.assert_array_equal(c.rattlers, state.rattlers)
    np.testing.assert_array_equal(c.nonzero_pairs, state.nonzero_pairs)
    np.testing.assert_array_equal(c.nonzero_walls, state.nonzero_walls)
    assert c.criteria["gap"] == state.gap and c.criteria["eps_tol"] == state.eps_tol
    assert c.criteria["gap_in_radii"] == 4.0 and c.eps_tol is None      # the settings stay as given
    assert c.n_bulk == int(state.bulk.sum()) > 0
    assert c.z == state.z_bulk
    assert c.z_non_rattlers == c.contacts_non_rattlers[state.bulk & ~state.rattlers].mean()


def test_settings_override_the_states_criteria(run):
    """Coordination(eps_tol, gap_in_radii) on a default State equals a State made with those criteria."""
    rec, k = run["rec"], run["k"]
    other = inspection.state_of_record(rec, k, eps_tol=2e-2, gap_in_radii=2.0)
    c = stats.Coordination(eps_tol=2e-2, gap_in_radii=2.0).compute(rec[k])
    default = stats.Coordination().compute(rec[k])
    assert c.n_bulk == int(other.bulk.sum()) > default.n_bulk     # a thinner wall layer: more bulk
    assert c.n_pp_nonzero == int(other.nonzero_pairs.sum()) < default.n_pp_nonzero
    np.testing.assert_array_equal(c.rattlers, other.rattlers)
    assert c.z == other.z_bulk and c.criteria == {"eps_tol": 2e-2, "gap": other.gap, "gap_in_radii": 2.0}
    row = coordination.coordination(rec.positions(k), rec.radii, rec.pair_contacts(k), rec.wall_contacts(k),
                                    other.die_radius, other.lower_z, other.upper_z, 2e-2, other.gap)
    assert (c.z, c.z_non_rattlers, c.n_rattlers) == (row.z, row.z_non_rattlers, row.n_rattlers)


def test_fabric_equals_the_analysis(run):
    state, sample = run["state"], run["sample"]
    # the bulk of this small bed has 4 pair contacts: analyze reports an error there, compute raises it
    assert "error" in sample.fabric["all"]["count"]
    with pytest.raises(FitError, match="too few contacts"):
        stats.Fabric().compute(state)
    near = stats.Fabric(region="near_wall").compute(state)
    _same(near.summary, sample.fabric_near_wall, "near-wall fabric")
    _same(near.projection, {w: sample.fabric_near_wall["all"][w]["projection"] for w in ("count", "force")})
    _same(near.fit, {w: sample.fabric_near_wall["all"][w]["fit"] for w in ("count", "force")})
    assert near.n == sample.fabric_near_wall["all"]["count"]["n"] == near.normals.shape[0] == near.forces.size
    strong = stats.Fabric(region="near_wall", strong=True).compute(state)
    _same(strong.projection, {w: sample.fabric_near_wall["strong"][w]["projection"] for w in ("count", "force")})
    assert strong.n == sample.fabric_near_wall["strong"]["count"]["n"] < near.n
    assert strong.forces.min() > near.forces.mean() and strong.forces.size == strong.normals.shape[0] == strong.n
    # the region of every non-zero pair: the function on those contacts
    every = stats.Fabric(region="all").compute(state)
    nz = state.nonzero_pairs
    _same(every.summary, stats.fabric_summary(state.pair_table["normal"][nz], state.pair_table["force"][nz]))
    # x = |n_z| of the recorded unit normals (divided by their norm: equal to round-off)
    np.testing.assert_allclose(every.axial_cosine, np.abs(state.pair_table["normal"][nz][:, 2]), rtol=1e-12)


def test_fabric_bins_reach_the_fits(run):
    coarse = stats.Fabric(bins=6, region="all").compute(run["state"])
    assert coarse.fit["count"]["order1"]["dof"] == 6 - 1
    assert stats.Fabric(region="all").compute(run["state"]).fit["count"]["order1"]["dof"] == 18 - 1


def test_structure_equals_the_analysis(run):
    state, sample = run["state"], run["sample"]
    s = stats.Structure().compute(state)
    _same(s.summary, sample.structure, "structure")
    np.testing.assert_array_equal(s.q6, state.q6)
    np.testing.assert_array_equal(s.bulk, state.bulk)
    assert s.crystalline_fraction == sample.structure["crystalline_fraction"] == s.crystalline.mean()
    assert s.crystalline_fraction_bulk == s.crystalline[s.bulk].mean()
    assert set(np.unique(s.lattice)) <= {"", "fcc", "hcp", "bcc"}
    assert np.all((s.lattice != "") == s.crystalline)
    # the other neighbour rule: structure.summary with the non-zero contacts
    by_contacts = stats.Structure(neighbours="contacts").compute(state)
    direct = structure.summary(state.positions, state.radii, walls={"die_radius": state.die_radius,
                                                                    "lower_z": state.lower_z,
                                                                    "upper_z": state.upper_z},
                               contacts=state.pair_table, eps_tol=state.eps_tol, neighbours="contacts",
                               per_particle=True)
    per_particle = direct.pop("per_particle")
    _same(by_contacts.summary, direct, "contact neighbours")
    np.testing.assert_array_equal(by_contacts.q4, per_particle["q4"])
    assert not np.array_equal(by_contacts.q6, s.q6, equal_nan=True)


def test_distributions_equal_the_analysis(run):
    for sample in run["samples"]:
        for contact in compute.CONTACT_SETS:
            _check_distributions(run["rec"][sample.record], sample, contact, run["m"])
    # the path of the radius form's limit is taken somewhere (else this test no longer checks it)
    assert any(sample.radius_limits for sample in run["samples"])


def _check_distributions(state, sample, contact, m):
    for make, reported, samples in ((lambda: stats.ForceDistribution(m, contact), sample.forces,
                                     sample.force_samples),
                                    (lambda: stats.ContactRadiusDistribution(contact), sample.radii,
                                     sample.radius_samples)):
        obj = make()
        if isinstance(reported[contact], str):        # the bulk pairs of this small bed: too few to fit
            with pytest.raises(FitError) as err:
                obj.compute(state)
            assert str(err.value) == reported[contact]
            assert not obj.computed
            continue
        obj.compute(state)
        _same(obj.fit.to_json(), reported[contact].to_json(), f"{contact} fit")
        np.testing.assert_array_equal(obj.samples, samples[contact])
        if isinstance(obj, stats.ContactRadiusDistribution):
            _same(obj.limit, sample.radius_limits.get(contact))
            assert obj.contact_radii.size == obj.fit.n


def test_the_bulk_pairs_fit_with_a_thinner_wall_layer(run):
    """gap_in_radii reaches the contact sets: at 1 radius the bulk pair contacts are enough for a fit."""
    f = stats.ForceDistribution(run["m"], "pp", gap_in_radii=1.0).compute(run["state"])
    assert f.fit.n == f.forces.size >= 50
    bulk = stats.Coordination(gap_in_radii=1.0).compute(run["state"]).bulk
    pairs = run["state"].pair_table
    inside = run["state"].nonzero_pairs & bulk[pairs["i"]] & bulk[pairs["j"]]
    np.testing.assert_array_equal(f.forces, pairs["force"][inside])


def test_a_law_with_force_as_contact_area_fits_with_q_three_halves(run):
    """m = inf (Hooke's F ~ a^2, as compacta.analysis.hardening_exponent gives it): q = 3/(2 + 0) = 3/2."""
    fit = stats.ForceDistribution(float("inf"), "pw").compute(run["state"]).fit
    assert fit.model.q == 1.5
    _same(fit.to_json(), stats.fit_forces(stats.ForceDistribution(5.0, "pw").compute(run["state"]).forces,
                                          float("inf"), "pw").to_json())


def test_the_array_form_equals_the_state_form(run):
    state, m = run["state"], run["m"]
    arrays = _arrays(state)
    for make, names in ((stats.Coordination, ("z", "z_non_rattlers", "contacts", "bulk", "rattlers", "criteria")),
                        (lambda: stats.Fabric(region="near_wall", strong=True), ("summary", "normals", "projection")),
                        (stats.Structure, ("summary", "q4", "q6", "w6", "crystalline", "lattice")),
                        (lambda: stats.ForceDistribution(m, "pw"), ("forces", "samples")),
                        (lambda: stats.ContactRadiusDistribution("pp_near_wall"), ("contact_radii", "limit"))):
        from_state, from_arrays = make().compute(state), make().compute(**arrays)
        for name in names:
            _same(getattr(from_arrays, name), getattr(from_state, name), f"{type(from_state).__name__}.{name}")
    # a wall statistic needs no pairs, a pair statistic no walls
    walls_only = {k: v for k, v in arrays.items() if k != "pairs"}
    _same(stats.ForceDistribution(m, "pw").compute(**walls_only).fit.to_json(),
          stats.ForceDistribution(m, "pw").compute(state).fit.to_json())
    pairs_only = {k: v for k, v in arrays.items() if k != "walls"}
    _same(stats.Structure().compute(**pairs_only).summary, stats.Structure().compute(state).summary)


def test_every_declared_result_is_there_after_compute(run):
    state, m = run["state"], run["m"]
    for obj in (stats.Coordination(), stats.Fabric(region="all"), stats.Structure(), stats.ForceDistribution(m, "pw"),
                stats.ContactRadiusDistribution("pw")):
        obj.compute(state)
        names = [name for klass in type(obj).__mro__ for name, value in vars(klass).items()
                 if isinstance(value, compute._Result)]
        assert "criteria" in names and len(names) > 3
        for name in names:
            getattr(obj, name)
        assert set(obj._results) == set(names), type(obj).__name__      # nothing computed that is not declared


def test_compute_returns_self_and_results_are_read_only(run):
    c = stats.Coordination()
    assert not c.computed
    assert c.compute(run["state"]) is c and c.computed
    assert stats.Structure().compute(run["state"]).crystalline_fraction >= 0.0       # chained
    with pytest.raises(AttributeError):
        c.z = 1.0
    with pytest.raises(ValueError, match="read-only"):
        c.contacts[0] = 99
    with pytest.raises(ValueError, match="read-only"):
        stats.Structure().compute(run["state"]).q6[0] = 0.0
    assert run["state"].positions.flags.writeable          # the state's own arrays are left as they were


@pytest.mark.parametrize("make, name", [(stats.Coordination, "z"), (stats.Fabric, "projection"),
                                        (stats.Structure, "q6"), (lambda: stats.ForceDistribution(5.0), "fit"),
                                        (stats.ContactRadiusDistribution, "limit")])
def test_results_before_compute_raise(make, name):
    obj = make()
    with pytest.raises(RuntimeError, match=rf"call compute\(\.\.\.\) first \({name} "):
        getattr(obj, name)


def test_a_failed_compute_leaves_no_earlier_results(run):
    c = stats.Coordination().compute(run["state"])
    with pytest.raises(ValueError, match="pairs"):
        c.compute(**{k: v for k, v in _arrays(run["state"]).items() if k != "pairs"})
    with pytest.raises(RuntimeError, match="call compute"):
        c.z


def test_too_few_contacts_for_a_fabric():
    positions = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.9], [0.0, 0.9, 1.0]])
    pairs = {"i": np.array([0, 0]), "j": np.array([1, 2]), "overlap": np.array([0.1, 0.1]),
             "force": np.array([1.0, 2.0]), "normal": np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])}
    with pytest.raises(FitError, match=r"Fabric \(all region, all contacts\): too few contacts \(2\)"):
        stats.Fabric(region="all").compute(positions=positions, radii=np.full(3, 0.5), pairs=pairs,
                                           die_radius=0.0, lower_z=0.0, upper_z=3.0)


def test_bad_input(run):
    state = run["state"]
    arrays = _arrays(state)
    with pytest.raises(ValueError, match="not both"):
        stats.Coordination().compute(state, positions=state.positions)
    with pytest.raises(TypeError, match=r"takes a compacta.inspection.State .* Recording has no pair_table"):
        stats.Coordination().compute(run["rec"])
    with pytest.raises(ValueError, match="walls missing"):
        stats.Coordination().compute(**{k: v for k, v in arrays.items() if k != "walls"})
    with pytest.raises(ValueError, match="upper_z"):
        stats.Coordination().compute(**{**arrays, "upper_z": state.lower_z - 1.0})
    with pytest.raises(ValueError, match="radii"):
        stats.Coordination().compute(**{**arrays, "radii": state.radii[:-1]})
    bad = dict(state.pair_table, j=state.pair_table["j"] + state.n)
    with pytest.raises(ValueError, match=r"pairs\['j'\] holds particle indices outside"):
        stats.Coordination().compute(**{**arrays, "pairs": bad})
    without_force = {k: v for k, v in state.pair_table.items() if k != "force"}
    with pytest.raises(ValueError, match="pairs lacks the column"):
        stats.Fabric().compute(**{**arrays, "pairs": without_force})
    nan_positions = state.positions.copy()
    nan_positions[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        stats.Structure().compute(**{**arrays, "positions": nan_positions})
    for make, message in ((lambda: stats.Coordination(eps_tol=-1.0), "eps_tol"),
                          (lambda: stats.Coordination(gap_in_radii=float("nan")), "gap_in_radii"),
                          (lambda: stats.Fabric(bins=2), "bins"), (lambda: stats.Fabric(region="wall"), "region"),
                          (lambda: stats.Fabric(strong="yes"), "strong"),
                          (lambda: stats.Structure(neighbours="voronoi"), "neighbours"),
                          (lambda: stats.Structure(cutoff=0.0), "cutoff"),
                          (lambda: stats.ForceDistribution(0.0), "m"),
                          (lambda: stats.ForceDistribution(float("nan")), "m"),
                          (lambda: stats.ForceDistribution("five"), "m"),
                          (lambda: stats.ForceDistribution(5.0, contact="wall"), "contact"),
                          (lambda: stats.ContactRadiusDistribution("walls"), "contact")):
        with pytest.raises(ValueError, match=message):
            make()
