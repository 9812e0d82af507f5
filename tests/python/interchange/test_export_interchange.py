"""compacta export --xyz / --lammps / --gsd / --vtk: a real compaction written in the OVITO formats and read
back by ASE, by gsd and by a LAMMPS dump reader written to the format's description, with particle counts,
ids, radii, fields and the per-record values."""
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest

from lammps_dump_reader import read_dump

import compacta  # noqa: E402
from compacta import cli  # noqa: E402
from compacta.interchange import particle_fields, punch_travel  # noqa: E402

RECORDS = "0,5,-1"


@pytest.fixture(scope="module")
def exported(small_compaction, tmp_path_factory):
    recording = small_compaction
    out = tmp_path_factory.mktemp("interchange")
    outputs = {"xyz": out / "run.xyz", "lammps": out / "run.dump", "gsd": out / "run.gsd", "vtk": out / "vtk"}
    argv = ["export", recording, "--records", RECORDS, "--quiet"]
    for fmt, path in outputs.items():
        if fmt == "gsd" and not _has("gsd.hoomd"):
            continue
        if fmt == "vtk" and not _has("vtkmodules.all"):
            continue
        argv += [f"--{fmt}", str(path)]
    assert cli.main(argv) == 0
    with compacta.open(recording) as rec:
        chosen = [k % len(rec) for k in (0, 5, -1)]
        expected = [(rec[k], particle_fields(rec[k])) for k in chosen]
        travel = punch_travel(rec)[chosen]
    return outputs, expected, travel


def _has(module):
    try:
        __import__(module)
        return True
    except ImportError:
        return False


def test_extended_xyz_read_by_ase(exported):
    ase_io = pytest.importorskip("ase.io", reason="python3-ase is not installed")
    outputs, expected, travel = exported
    frames = ase_io.read(str(outputs["xyz"]), index=":", format="extxyz")
    assert len(frames) == len(expected)
    for atoms, (state, fields), t in zip(frames, expected, travel):
        assert len(atoms) == state.n == 300
        np.testing.assert_array_equal(atoms.positions, state.positions)        # 17 digits: exact
        np.testing.assert_array_equal(atoms.arrays["id"], np.arange(state.n))
        np.testing.assert_array_equal(atoms.arrays["radius"], state.radii)
        for name in ("contacts", "wall_contacts", "bulk", "rattler"):
            np.testing.assert_array_equal(atoms.arrays[name], fields[name])
        for name in ("force_sum", "overlap_sum", "net_force", "wall_force", "q6"):
            np.testing.assert_array_equal(atoms.arrays[name], fields[name])
        assert atoms.info["step"] == state.step and atoms.info["record"] == state.record
        assert atoms.info["rho"] == state.rho and atoms.info["sigma_upper"] == state.sigma_upper
        assert atoms.info["punch_travel"] == t
        assert not atoms.pbc.any()
        assert atoms.cell[2, 2] == pytest.approx(state.upper_z - state.lower_z)


def test_lammps_dump_read_to_the_format(exported):
    outputs, expected, _ = exported
    snapshots = read_dump(outputs["lammps"])
    assert len(snapshots) == len(expected)
    for snap, (state, fields) in zip(snapshots, expected):
        assert snap["timestep"] == state.step
        assert snap["n"] == state.n == len(snap["columns"]["id"])
        assert snap["boundary"] == ["ff", "ff", "ff"]
        np.testing.assert_allclose(snap["box"][2], [state.lower_z, state.upper_z], rtol=0, atol=0)
        c = snap["columns"]
        assert list(c)[:6] == ["id", "type", "x", "y", "z", "radius"]
        np.testing.assert_array_equal(c["id"], np.arange(1, state.n + 1))      # LAMMPS ids count from 1
        np.testing.assert_array_equal(c["type"], np.ones(state.n))
        np.testing.assert_array_equal(np.column_stack([c["x"], c["y"], c["z"]]), state.positions)
        np.testing.assert_array_equal(c["radius"], state.radii)
        for name in ("contacts", "wall_contacts", "force_sum", "net_force", "bulk", "q6"):
            np.testing.assert_array_equal(c[name], fields[name])
    last = snapshots[-1]["columns"]          # loaded at the last record: the fields are not all zero
    assert last["contacts"].sum() > 0 and last["wall_contacts"].sum() > 0 and last["force_sum"].max() > 0


def test_gsd_read_by_gsd(exported):
    hoomd = pytest.importorskip("gsd.hoomd", reason="python3-gsd is not installed")
    outputs, expected, travel = exported
    with hoomd.open(str(outputs["gsd"]), mode="rb") as trajectory:
        assert len(trajectory) == len(expected)
        for frame, (state, fields), t in zip(trajectory, expected, travel):
            assert frame.configuration.step == state.step
            assert frame.particles.N == state.n
            np.testing.assert_allclose(frame.particles.position, state.positions, rtol=1e-6)  # float32
            np.testing.assert_allclose(frame.particles.diameter, 2 * state.radii, rtol=1e-6)
            box = frame.configuration.box
            assert np.all(np.abs(frame.particles.position) <= np.array(box[:3]) / 2)   # inside HOOMD's box
            np.testing.assert_array_equal(frame.log["particles/id"], np.arange(state.n))
            np.testing.assert_array_equal(frame.log["particles/force_sum"], fields["force_sum"])
            np.testing.assert_array_equal(frame.log["particles/wall_contacts"], fields["wall_contacts"])
            pairs = state.pair_table
            assert frame.bonds.N == len(pairs["i"]) > 0
            np.testing.assert_array_equal(frame.bonds.group, np.column_stack([pairs["i"], pairs["j"]]))
            np.testing.assert_array_equal(frame.log["bonds/force"], pairs["force"])
            assert frame.log["compacta/rho"][0] == state.rho
            assert frame.log["compacta/punch_travel"][0] == t


def test_vtk_carries_ids_wall_contacts_and_time_values(exported):
    vtk = pytest.importorskip("vtkmodules.all", reason="python3-vtk9 is not installed")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    outputs, expected, travel = exported
    out = outputs["vtk"]

    def read(path):
        reader = vtk.vtkXMLPolyDataReader()
        reader.SetFileName(str(path))
        reader.Update()
        return reader.GetOutput()

    for (state, fields), t in zip(expected[1:], travel[1:]):   # records with wall contacts
        particles = read(out / f"particles_{state.record:05d}.vtp")
        np.testing.assert_array_equal(vtk_to_numpy(particles.GetPointData().GetArray("id")), np.arange(state.n))
        assert vtk_to_numpy(particles.GetFieldData().GetArray("punch_travel"))[0] == t
        walls = read(out / f"wall_contacts_{state.record:05d}.vtp")
        w = state.wall_table
        assert walls.GetNumberOfLines() == len(w["particle"]) > 0
        np.testing.assert_array_equal(vtk_to_numpy(walls.GetCellData().GetArray("particle")), w["particle"])
        np.testing.assert_array_equal(vtk_to_numpy(walls.GetCellData().GetArray("force")), w["force"])
        ends = vtk_to_numpy(walls.GetPoints().GetData()).reshape(2, -1, 3)[1]
        # a contact with a punch lies on the punch plane, one with the die on its cylinder
        names = np.array(state.wall_names)[w["wall"]]
        np.testing.assert_allclose(ends[names == "lower_punch", 2], state.lower_z, atol=1e-12)
        np.testing.assert_allclose(ends[names == "upper_punch", 2], state.upper_z, atol=1e-12)
        np.testing.assert_allclose(np.hypot(*ends[names == "die", :2].T), state.die_radius, rtol=1e-9)
    for suffix, axis in (("", "step"), ("_rho", "rho"), ("_travel", "punch_travel")):
        datasets = ElementTree.parse(out / f"compaction300{suffix}.pvd").getroot().find("Collection")
        times = [float(d.get("timestep")) for d in datasets if d.get("part") == "0"]
        want = [s.step if axis == "step" else (s.rho if axis == "rho" else t) for (s, _), t in zip(expected, travel)]
        assert times == want                 # a compaction only loads: every record on each time axis
        assert times == sorted(times)


def test_export_needs_an_output(small_compaction, capsys):
    recording = small_compaction
    assert cli.main(["export", recording]) == 2
    assert "give at least one output" in capsys.readouterr().err


def test_time_axes_of_a_run_that_unloads_keep_its_loading_branch(tmp_path):
    pytest.importorskip("vtkmodules.all", reason="python3-vtk9 is not installed")
    import synthetic_recording as sr
    from compacta import export_vtk
    path = sr.make_compaction(tmp_path / "unloads.h5", n_records=6, unloading_records=3, height_radii=8.0)
    with compacta.open(path) as rec:
        rho = rec.observables["density"]
        assert np.argmax(rho) == 5 and len(rec) == 9
        export_vtk.export(rec, tmp_path / "vtk", order=False)

    def times(suffix):
        root = ElementTree.parse(tmp_path / "vtk" / f"unloads{suffix}.pvd").getroot().find("Collection")
        return [(d.get("timestep"), d.get("file")) for d in root if d.get("part") == "0"]
    assert len(times("")) == 9                                   # by step: every record
    by_rho = times("_rho")
    assert [f for _, f in by_rho] == [f"particles_{k:05d}.vtp" for k in range(6)]   # the loading branch
    assert [float(t) for t, _ in by_rho] == list(rho[:6])
    assert len(times("_travel")) == 6


def _collection(directory, name):
    """(record, part, timestep) of every DataSet of a .pvd; the record read from the file name."""
    root = ElementTree.parse(directory / name).getroot().find("Collection")
    return [(int(d.get("file").rsplit("_", 1)[1].split(".")[0]), int(d.get("part")), d.get("timestep"))
            for d in root]


def test_collections_name_each_record_once_in_record_order(tmp_path):
    """Records given out of order and twice: each collection names them once, by record, and the rho axis
    rises over the recording's order, not over the order they were written in."""
    pytest.importorskip("vtkmodules.all", reason="python3-vtk9 is not installed")
    import synthetic_recording as sr
    from compacta import export_vtk
    path = sr.make_compaction(tmp_path / "run.h5", n_records=6, height_radii=8.0)
    with compacta.open(path) as rec:
        rho = rec.observables["density"]
        export_vtk.export(rec, tmp_path / "vtk", records=[4, 1, 3, 1], order=False, cells=False)
    for name in ("run.pvd", "run_rho.pvd"):
        datasets = _collection(tmp_path / "vtk", name)
        assert [(k, part) for k, part, _ in datasets] == [(k, part) for k in (1, 3, 4) for part in range(4)], name
    assert [float(t) for k, part, t in _collection(tmp_path / "vtk", "run_rho.pvd") if part == 0] == \
        [rho[1], rho[3], rho[4]]


def test_an_export_stopped_mid_record_names_only_the_records_it_completed(tmp_path, monkeypatch):
    """Ctrl-C while record 2's wall contacts file is written: records 0 and 1 are in every collection, record 2
    (its particles and contacts files written) in none."""
    pytest.importorskip("vtkmodules.all", reason="python3-vtk9 is not installed")
    import synthetic_recording as sr
    from compacta import export_vtk
    from compacta.interchange import vtk_file
    path = sr.make_compaction(tmp_path / "run.h5", n_records=4, height_radii=8.0)
    write = vtk_file._write

    def interrupted_at_record_2(poly, file):
        if file.endswith("wall_contacts_00002.vtp"):
            raise KeyboardInterrupt
        write(poly, file)
    monkeypatch.setattr(vtk_file, "_write", interrupted_at_record_2)
    with compacta.open(path) as rec, pytest.raises(KeyboardInterrupt):
        export_vtk.export(rec, tmp_path / "vtk", order=False, cells=False)
    for name in ("run.pvd", "run_rho.pvd", "run_travel.pvd"):
        datasets = _collection(tmp_path / "vtk", name)
        assert [(k, part) for k, part, _ in datasets] == [(k, part) for k in (0, 1) for part in range(4)], name
        assert all((tmp_path / "vtk" / f"{export_vtk.PARTS[part]}_{k:05d}.vtp").is_file() for k, part, _ in datasets)
    assert (tmp_path / "vtk" / "contacts_00002.vtp").is_file()      # written, but its record is not complete
