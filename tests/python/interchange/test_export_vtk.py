"""compacta export --vtk: a real compaction written as VTK files and read back with VTK's readers."""
import os
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest

vtk = pytest.importorskip("vtkmodules.all", reason="python3-vtk9 is not installed")
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

import compacta  # noqa: E402
from compacta import cli, export_vtk  # noqa: E402


def read_polydata(path):
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(path)
    reader.Update()
    return reader.GetOutput()


def point_array(poly, name):
    return vtk_to_numpy(poly.GetPointData().GetArray(name))


def cell_array(poly, name):
    return vtk_to_numpy(poly.GetCellData().GetArray(name))


@pytest.fixture(scope="module")
def exported(small_compaction, tmp_path_factory):
    recording = small_compaction
    out = tmp_path_factory.mktemp("vtk")
    assert cli.main(["export", recording, "--vtk", str(out)]) == 0
    return recording, out


def test_time_series_lists_every_record(exported):
    recording, out = exported
    with compacta.open(recording) as rec:
        n_records, steps = len(rec), list(rec.steps)
    datasets = ElementTree.parse(out / "compaction300.pvd").getroot().find("Collection").findall("DataSet")
    assert len(datasets) == len(export_vtk.PARTS) * n_records
    assert sorted({int(d.get("timestep")) for d in datasets}) == sorted(steps)
    for d in datasets:
        assert os.path.isfile(out / d.get("file"))


def test_particles_contacts_walls_match_the_recording(exported):
    recording, out = exported
    with compacta.open(recording) as rec:
        for k in (0, len(rec) // 2, len(rec) - 1):
            state = rec[k]
            particles = read_polydata(str(out / f"particles_{k:05d}.vtp"))
            assert particles.GetNumberOfPoints() == rec.n_particles == particles.GetNumberOfVerts()
            np.testing.assert_allclose(vtk_to_numpy(particles.GetPoints().GetData()), rec.positions(k))
            np.testing.assert_allclose(point_array(particles, "radius"), rec.radii)
            np.testing.assert_array_equal(point_array(particles, "contacts"), state.particles.contacts)
            np.testing.assert_allclose(point_array(particles, "force_sum"), state.particles.force_sum)
            assert point_array(particles, "bulk").sum() == state.bulk.sum()
            assert point_array(particles, "q6").shape == (rec.n_particles,)
            np.testing.assert_allclose(point_array(particles, "local_density"), state.particles.local_density)
            assert point_array(particles, "cell_volume").sum() == pytest.approx(state.laguerre.die_volume, rel=1e-9)
            rho = vtk_to_numpy(particles.GetFieldData().GetArray("rho"))[0]
            assert rho == pytest.approx(rec.observables["density"][k])

            contacts = read_polydata(str(out / f"contacts_{k:05d}.vtp"))
            pairs = rec.pair_contacts(k)
            assert contacts.GetNumberOfLines() == len(pairs["i"])
            np.testing.assert_allclose(cell_array(contacts, "force"), pairs["force"])
            np.testing.assert_allclose(cell_array(contacts, "contact_radius"), pairs["contact_radius"])
            lines = vtk_to_numpy(contacts.GetLines().GetConnectivityArray()).reshape(-1, 2)
            np.testing.assert_array_equal(lines, np.column_stack([pairs["i"], pairs["j"]]))

            walls = read_polydata(str(out / f"walls_{k:05d}.vtp"))
            assert set(cell_array(walls, "wall")) == {0, 1, 2}
            z = vtk_to_numpy(walls.GetPoints().GetData())[:, 2]
            assert z.max() == pytest.approx(rec.observables["upper_punch_z"][k])
            upper = cell_array(walls, "force")[cell_array(walls, "wall") == 1]
            wall_contacts = rec.wall_contacts(k)
            assert upper[0] == pytest.approx(wall_contacts["force"][wall_contacts["wall"] == 1].sum())
    # the bed jammed: the last state carries load
    assert cell_array(read_polydata(str(out / f"contacts_{len(rec) - 1:05d}.vtp")), "force").max() > 0


def test_bad_records_are_named(exported, capsys):
    recording, out = exported
    assert cli.main(["export", recording, "--vtk", str(out), "--records", "999"]) == 2
    assert "out of range" in capsys.readouterr().err
