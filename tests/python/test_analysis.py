"""The per-recording driver and `compacta analyze` end to end on a synthetic recording, and the errors
for files that are not (complete) compacta recordings."""
import argparse
import json

import h5py
import numpy as np
import pytest

import synthetic_recording as sr
from compacta.cli import analyze as analyze_cli
from compacta.recording import RecordingError
from compacta.analysis import analyze
from compacta.stats import SCHEMA_VERSION


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    return sr.make_compaction(tmp_path_factory.mktemp("rec") / "synthetic.h5")


@pytest.fixture(scope="module")
def result(recording):
    return analyze(recording, states=[6, -1])


def is_estimate(entry):
    return set(entry) >= {"value", "ci95"} and len(entry["ci95"]) == 2


def test_json_schema_top_level(result):
    j = result.json
    assert j["schema"] == "compacta-analysis" and j["schema_version"] == SCHEMA_VERSION
    for key in ("parameters", "settings", "steps", "jamming", "pressure", "forces", "radii", "fabric"):
        assert key in j
    assert j["parameters"]["law"] == "storakers" and j["parameters"]["m"] == 3.0
    for name in ("rho_c", "Z_c", "Z_0", "theta"):
        assert is_estimate(j["jamming"][name])
    for name in ("K", "beta", "rho_c"):
        assert is_estimate(j["pressure"][name])
    json.dumps(j, allow_nan=False)                  # strict JSON: no NaN


def test_per_step_quantities(result):
    steps = result.json["steps"]
    n = 14
    for key in ("rho", "sigma_upper", "sigma_lower", "die_pressure", "Z", "Z_non_rattlers", "n_pp_nonzero",
                "n_pw_nonzero", "loaded"):
        assert len(steps[key]) == n
    loaded = np.array(steps["loaded"])
    assert not loaded[:2].any() and loaded[2:].all()      # rho <= rho_c = 0.60 for the first two
    # sub-threshold contacts are not counted: the nonzero count is the designed Z N / 2
    z = np.array([v if v is not None else np.nan for v in steps["Z"]])
    assert np.all(np.diff(z[loaded]) > -0.5)              # grows with rho (up to sampling noise)
    assert np.all(np.array(steps["Z_non_rattlers"], dtype=float)[loaded] >= z[loaded] - 1e-9)


def test_onset_bracket_is_the_last_unjammed_and_first_loaded_state(result):
    steps, onset = result.json["steps"], result.json["jamming"]["onset"]
    rho = np.array(steps["rho"])
    # the synthetic run's first two states are unjammed, the rest loaded
    assert onset["last_unjammed_rho"] == rho[1] and onset["first_loaded_rho"] == rho[2]
    assert onset["width"] == pytest.approx(rho[2] - rho[1])
    assert onset["last_unjammed_rho"] <= result.json["jamming"]["rho_c"]["value"] <= onset["first_loaded_rho"]


def test_fits_are_near_the_synthetic_truth(result):
    t = sr.TRUTH
    j = result.json
    assert abs(j["jamming"]["rho_c"]["value"] - t["rho_c"]) < 0.02
    assert abs(j["pressure"]["beta"]["value"] - t["beta"]) < 0.5
    assert "K_over_kappa" in j["pressure"]


def test_per_state_entries(result):
    j = result.json
    assert j["settings"]["states"] == [6, 13]
    for key in ("forces", "radii"):
        assert [s["record"] for s in j[key]["states"]] == [6, 13]
    state = j["forces"]["states"][1]
    assert set(state["pp"]) >= {"alpha", "gamma", "derived", "n"}
    assert set(state["pw"]) >= {"alpha", "lambda", "derived", "n"}
    assert is_estimate(state["pp"]["alpha"]) and is_estimate(state["pw"]["lambda"])
    radii = j["radii"]["states"][1]["pp"]
    assert all(is_estimate(radii[n]) for n in ("alpha", "a_0", "gamma", "lambda"))
    fab = j["fabric"]["states"][1]
    for subset in ("all", "strong"):
        for weighting in ("count", "force"):
            entry = fab[subset][weighting]
            assert all(is_estimate(entry["projection"][n]) for n in ("a20", "a40", "a60"))
            assert is_estimate(entry["fit"]["order3"]["a60"])
    # the driver uses exactly the non-zero pair contacts of that record, split by the bulk region of Z
    from compacta import recording as rec_module
    from compacta.stats import bulk_mask, fabric, nonzero_pairs
    with rec_module.open(result.json["source"]["path"]) as rec:
        pairs = rec.pair_contacts(13)
        keep = nonzero_pairs(pairs, rec.radii, 5e-5)
        bulk = bulk_mask(rec.positions(13), rec.parameters["die_radius"], rec.observables["lower_punch_z"][13],
                         rec.observables["upper_punch_z"][13], 4.0 * rec.radii.mean())
    in_bulk = keep & bulk[pairs["i"]] & bulk[pairs["j"]]
    direct = fabric.projection(fabric.axial_cosine(pairs["normal"][in_bulk]))
    assert fab["region"] == "bulk"
    assert 0 < fab["all"]["count"]["n"] == int(in_bulk.sum())
    assert fab["all"]["count"]["n"] + fab["near_wall"]["all"]["count"]["n"] == int(keep.sum()) < pairs["i"].size
    assert fab["all"]["count"]["projection"]["a20"]["value"] == pytest.approx(direct["a20"].value)
    forces = j["forces"]["states"][1]
    assert forces["pp"]["n"] == int(in_bulk.sum())
    assert forces["pp"]["n"] + forces["pp_near_wall"]["n"] == int(keep.sum())
    for kind in ("pp", "pp_near_wall", "pw"):
        assert "region" in forces[kind] and "region" in j["radii"]["states"][1][kind]
        gof = forces[kind]["goodness_of_fit"]
        assert 0 <= gof["ks_statistic"] <= 1 and 0 <= gof["ks_p_value"] <= 1
        assert isinstance(gof["describes_data"], bool)
    structure = j["structure"]["states"][1]
    for key in ("crystalline_fraction_bulk", "crystalline_fraction_wall", "layered_bond_fraction", "q6bar_mean"):
        assert key in structure
    assert set(structure["layering"]) >= {"lower_punch", "upper_punch", "die_wall"}


def test_default_states_are_spread_over_loaded_records(recording):
    j = analyze(recording).json
    states = j["settings"]["states"]
    assert len(states) == 8 and states[0] == 2 and states[-1] == 13


def test_free_rho_c_mode(recording):
    j = analyze(recording, states=[], rho_c_mode="free").json
    assert j["pressure"]["rho_c_mode"] == "free"
    assert is_estimate(j["pressure"]["rho_c"])


def run_cli(argv):
    parser = argparse.ArgumentParser(prog="compacta")
    analyze_cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_writes_json_and_plots(recording, tmp_path, capsys):
    out = tmp_path / "out.json"
    plots = tmp_path / "plots"
    assert run_cli(["analyze", str(recording), "--json", str(out), "--plots", str(plots), "--states", "-1",
                    "--eps-tol", "1e-4", "--gap", "3"]) == 0
    j = json.loads(out.read_text())
    assert j["settings"]["eps_tol"] == 1e-4 and j["settings"]["gap_in_radii"] == 3.0
    names = sorted(p.name for p in plots.iterdir())
    assert names == ["compaction_equations.png", "coordination.png", "distributions_record13.png", "fabric_record13.png", "laguerre.png",
                     "layering.png", "parameters_vs_density.png", "pressure.png", "structure.png"]
    cells = j["laguerre"]["states"][0]
    assert cells["record"] == 13 and abs(cells["tiling_error"]) < 1e-9
    assert 0 <= cells["local_law"]["violating_fraction"] <= 1
    printed = capsys.readouterr().out
    assert "jamming: rho_c" in printed
    onset = j["jamming"]["onset"]
    assert (f"onset: between rho = {onset['last_unjammed_rho']:.4f} (last unjammed) and "
            f"{onset['first_loaded_rho']:.4f} (first loaded)") in printed
    network = j["jamming"]["network_at_onset"]
    assert network["rho"] == onset["first_loaded_rho"]
    assert f"bulk Z = {network['Z']:.3f}, N_c/3N_nr = {network['isostatic_ratio']:.3f}" in printed
    assert "crystalline bulk / near-wall" in printed and "layered bonds" in printed


def test_foreign_hdf5_file_is_a_clear_error(tmp_path, capsys):
    path = tmp_path / "foreign.h5"
    with h5py.File(path, "w") as f:
        f["data"] = np.arange(3)
    with pytest.raises(RecordingError, match="not a compacta recording"):
        analyze(path)
    assert run_cli(["analyze", str(path)]) == 2
    assert "not a compacta recording" in capsys.readouterr().err


def test_text_file_is_a_clear_error(tmp_path):
    path = tmp_path / "notes.h5"
    path.write_text("hello")
    with pytest.raises(RecordingError, match="not an HDF5 file"):
        analyze(path)


def small_record(observables=None):
    radii = np.full(2, 1.0)
    record = {"step": 0, "positions": np.array([[0, 0, 5.0], [0, 0, 7.0]]), "pairs": sr.empty_pairs(),
              "walls": sr.empty_walls(),
              "observables": observables or {"density": 0.5, "sigma_upper": 0.0, "sigma_lower": 0.0,
                                             "die_pressure": 0.0, "upper_punch_z": 12.0, "lower_punch_z": 0.0}}
    return radii, [record]


@pytest.mark.parametrize("omit, message", [
    ("observables/sigma_upper", "sigma_upper"),
    ("observables/upper_punch_z", "upper_punch_z"),
    ("contacts/wall", "contacts/wall"),
    ("contacts/pair", "contacts/pair"),
    ("particles/all/position", "position"),
])
def test_missing_field_names_what_is_missing(tmp_path, omit, message):
    path = tmp_path / "partial.h5"
    radii, records = small_record()
    sr.write_recording(path, radii, records, {"law": "hertz", "die_radius": 10.0}, omit=(omit,))
    with pytest.raises(RecordingError, match=message):
        analyze(path)


def test_missing_parameters_are_named(tmp_path):
    radii, records = small_record()
    path = tmp_path / "nolaw.h5"
    sr.write_recording(path, radii, records, {"die_radius": 10.0})
    with pytest.raises(RecordingError, match="'law'"):
        analyze(path)
    path = tmp_path / "nom.h5"
    sr.write_recording(path, radii, records, {"law": "storakers", "kappa": 1e9, "die_radius": 10.0})
    with pytest.raises(RecordingError, match="'m'"):
        analyze(path)
    path = tmp_path / "nodie.h5"
    sr.write_recording(path, radii, records, {"law": "hertz"})
    with pytest.raises(RecordingError, match="die_radius"):
        analyze(path)


def test_unloaded_recording_reports_fit_errors_not_crashes(tmp_path):
    radii, records = small_record()
    path = tmp_path / "loose.h5"
    sr.write_recording(path, radii, records, {"law": "hertz", "youngs_modulus": 210e9, "poisson_ratio": 0.3, "die_radius": 10.0})
    j = analyze(path).json
    assert "error" in j["jamming"] and "error" in j["pressure"]
    assert j["jamming"]["onset"]["first_loaded_rho"] is None and j["jamming"]["onset"]["width"] is None
    assert j["settings"]["states"] == [] and j["forces"]["states"] == []


def test_structure_with_contact_neighbours(recording):
    j = analyze(recording, states=[-1], structure_neighbours="contacts").json
    assert j["structure"]["neighbours"] == "contacts" and j["structure"]["cutoff"] is None
    state = j["structure"]["states"][0]
    # with contacts as bonds, a bulk particle's neighbours are its non-zero pair contacts, and a bulk
    # particle has no wall contacts: the mean equals Z
    assert state["mean_neighbours_bulk"] == pytest.approx(j["steps"]["Z"][-1], rel=1e-9)
    with pytest.raises(ValueError, match="structure_neighbours"):
        analyze(recording, states=[], structure_neighbours="voronoi")


def test_compaction_equations_fit_the_loaded_loading_branch(recording, result):
    eq = result.json["compaction_equations"]
    steps = result.json["steps"]
    loaded = [k for k, flag in enumerate(steps["loaded"]) if flag]
    assert eq["sigma"] == "sigma_upper"
    assert eq["heckel"]["fit"]["points"] == len(loaded) == eq["kawakita"]["fit"]["points"]
    assert eq["heckel"]["fit"]["pressure_range"] == [min(steps["sigma_upper"][k] for k in loaded),
                                                      max(steps["sigma_upper"][k] for k in loaded)]
    for name in ("P_y", "A", "D_A", "D_B"):
        assert is_estimate(eq["heckel"][name])
    for name in ("a", "b", "P_K"):
        assert is_estimate(eq["kawakita"][name])
    ce = eq["cooper_eaton"]                                  # on the same states
    assert "error" not in ce and ce["fit"]["points"] == len(loaded)
    for name in ("a_1", "k_1", "a_2", "k_2", "a_sum"):
        assert is_estimate(ce[name])
    assert ce["k_1"]["value"] < ce["k_2"]["value"]
    windowed = analyze(recording, states=[], equation_range=(eq["heckel"]["fit"]["pressure_range"][1] / 10, None))
    assert windowed.json["compaction_equations"]["heckel"]["fit"]["points"] < len(loaded)


def test_cli_prints_the_compaction_equations_and_checks_their_window(recording, capsys):
    assert run_cli(["analyze", str(recording), "--states", "-1", "--equation-range", "1e3,"]) == 0
    printed = capsys.readouterr().out
    assert "Heckel: P_y = " in printed and "Kawakita: a = " in printed and "R^2 = " in printed
    assert "Cooper-Eaton: " in printed
    for bad in ("5e9,1e8", "x,1e9", "1e8", "-1,"):
        with pytest.raises(SystemExit):
            run_cli(["analyze", str(recording), "--equation-range", bad])
        assert "--equation-range" in capsys.readouterr().err
