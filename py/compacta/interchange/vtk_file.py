"""ParaView output of a recording (VtkWriter, fed by compacta.interchange.export_records): per record the
particles, the contact network, the wall contacts and the walls as VTK PolyData files (written by VTK's own
XML writers, python3-vtk9), and .pvd collections that open them all as a time series.

    compacta export run.h5 --vtk out/      # then: paraview out/run.pvd (or out/run_rho.pvd)

Per record k (files named by k):

- particles_k.vtp: one vertex per particle with the point data of compacta.interchange.fields
  (PARTICLE_FIELDS: id, radius [m], contacts, overlap_sum [m], force_sum [N], net_force [N],
  wall_contacts, wall_force [N], bulk, rattler, q6, and the Laguerre cell's local_density and cell_volume
  [m^3], compacta.stats.laguerre). Show them as spheres with ParaView's Glyph filter
  (Sphere, scale array radius, scale factor 2: the glyph source has radius 0.5).
- contacts_k.vtp: the pair contacts as lines between particle centres, cell data i, j (particle ids),
  force [N], contact_radius [m], overlap [m], strong (0/1: force above the mean non-zero force).
- wall_contacts_k.vtp: the particle-wall contacts as lines from the particle's centre to its contact point
  on the wall (centre - normal (R - delta)), cell data particle (id), wall (index into the recording's wall
  names), force [N], delta [m], overlap [m], contact_radius [m].
- walls_k.vtp: the punches as discs and the die as an open cylinder, cell data wall (index into the
  recording's wall names) and force [N] (sum of the wall's contact forces).

Field data of every file: step, record, rho, punch_travel [m], sigma_upper, sigma_lower, die_pressure.
Three collections: RUN.pvd with time = the recorded step (every record), RUN_rho.pvd with time = rho and
RUN_travel.pvd with time = the punch travel [m] (compacta.interchange.punch_travel). A time axis must
increase, so the last two hold the records at which that value rises above every earlier record's: the
loading branch of a run that unloads (springback) or of a punch that backs off (VtkWriter: the rule).
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ElementTree

import numpy as np

from . import fields as interchange_fields

PARTS = ("particles", "contacts", "wall_contacts", "walls")
TIME_AXES = ("step", "rho", "punch_travel")   # the .pvd collections: RUN.pvd, RUN_rho.pvd, RUN_travel.pvd
CIRCLE_SIDES = 96


def _vtk():
    try:
        import vtkmodules.all as vtk  # noqa: F401 - python3-vtk9
        from vtkmodules.util import numpy_support
    except ImportError as err:
        raise ImportError("VTK export needs VTK's Python bindings: apt-get install python3-vtk9") from err
    return vtk, numpy_support


def _array(numpy_support, values, name):
    values = np.ascontiguousarray(values)
    if values.dtype == bool:
        values = values.astype(np.uint8)
    arr = numpy_support.numpy_to_vtk(values, deep=True)
    arr.SetName(name)
    return arr


def _cells(vtk, numpy_support, connectivity: np.ndarray, per_cell: int):
    """A vtkCellArray of cells with `per_cell` points each from a flat connectivity array."""
    connectivity = np.ascontiguousarray(connectivity, dtype=np.int64).reshape(-1)
    offsets = np.arange(0, connectivity.size + 1, per_cell, dtype=np.int64)
    cells = vtk.vtkCellArray()
    cells.SetData(numpy_support.numpy_to_vtkIdTypeArray(offsets, deep=True),
                  numpy_support.numpy_to_vtkIdTypeArray(connectivity, deep=True))
    return cells


def _points(vtk, numpy_support, xyz):
    points = vtk.vtkPoints()
    points.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(xyz, float).reshape(-1, 3), deep=True))
    return points


def _field_data(numpy_support, poly, values: dict):
    for name, value in values.items():
        poly.GetFieldData().AddArray(_array(numpy_support, np.array([value], float), name))


def _values_of(state, values):
    return values if values is not None else interchange_fields.frame_values(state, float("nan"))


def particles_polydata(state, order: bool = True, values: dict | None = None, fields: dict | None = None,
                       cells: bool = True):
    """The particles of a State as vtkPolyData (vertices with the point data listed in the module doc).
    values: the record's field data (compacta.interchange.frame_values); fields: its particle fields if
    already computed."""
    vtk, ns = _vtk()
    poly = vtk.vtkPolyData()
    poly.SetPoints(_points(vtk, ns, state.positions))
    poly.SetVerts(_cells(vtk, ns, np.arange(state.n), 1))
    data = poly.GetPointData()
    fields = interchange_fields.particle_fields(state, order=order, cells=cells) if fields is None else fields
    for name, column in fields.items():
        data.AddArray(_array(ns, column, name))
    _field_data(ns, poly, _values_of(state, values))
    return poly


def contacts_polydata(state, values: dict | None = None):
    """The pair contacts of a State as lines between the particle centres."""
    vtk, ns = _vtk()
    poly = vtk.vtkPolyData()
    poly.SetPoints(_points(vtk, ns, state.positions))
    pairs = state.pairs
    poly.SetLines(_cells(vtk, ns, np.column_stack([pairs.i, pairs.j]), 2))
    data = poly.GetCellData()
    for name, column in (("i", pairs.i.astype(np.int64)), ("j", pairs.j.astype(np.int64)), ("force", pairs.force),
                         ("contact_radius", pairs.contact_radius), ("overlap", pairs.overlap),
                         ("strong", state.strong)):
        data.AddArray(_array(ns, column, name))
    _field_data(ns, poly, _values_of(state, values))
    return poly


def wall_contact_points(state) -> np.ndarray:
    """Per wall contact, the point of the wall it touches: the wall's normal points into the particle, and
    the centre lies R - delta from the wall."""
    w = state.wall_table
    particle = w["particle"].astype(np.int64)
    gap = state.radii[particle] - w["delta"]
    return state.positions[particle] - np.asarray(w["normal"], float).reshape(-1, 3) * gap[:, None]


def wall_contacts_polydata(state, values: dict | None = None):
    """The particle-wall contacts of a State as lines from the particle centre to the wall."""
    vtk, ns = _vtk()
    w = state.wall_table
    particle = w["particle"].astype(np.int64)
    m = particle.size
    poly = vtk.vtkPolyData()
    poly.SetPoints(_points(vtk, ns, np.vstack([state.positions[particle], wall_contact_points(state)])))
    poly.SetLines(_cells(vtk, ns, np.column_stack([np.arange(m), m + np.arange(m)]), 2))
    data = poly.GetCellData()
    for name, column in (("particle", particle), ("wall", w["wall"].astype(np.int64)), ("force", w["force"]),
                         ("delta", w["delta"]), ("overlap", w["overlap"]), ("contact_radius", w["contact_radius"])):
        data.AddArray(_array(ns, column, name))
    _field_data(ns, poly, _values_of(state, values))
    return poly


def _disc(z, radius, flip):
    """Triangle fan of a disc at height z (points, triangles)."""
    t = np.linspace(0, 2 * np.pi, CIRCLE_SIDES, endpoint=False)
    rim = np.column_stack([radius * np.cos(t), radius * np.sin(t), np.full(t.size, z)])
    points = np.vstack([[0.0, 0.0, z], rim])
    k = np.arange(1, CIRCLE_SIDES + 1)
    tri = np.column_stack([np.zeros(CIRCLE_SIDES, int), k, np.roll(k, -1)])
    return points, tri[:, [0, 2, 1]] if flip else tri


def _tube(radius, z0, z1):
    """Open cylinder about the z axis from z0 to z1 (points, triangles), normals pointing inward."""
    t = np.linspace(0, 2 * np.pi, CIRCLE_SIDES, endpoint=False)
    ring = np.column_stack([radius * np.cos(t), radius * np.sin(t)])
    points = np.vstack([np.column_stack([ring, np.full(t.size, z0)]), np.column_stack([ring, np.full(t.size, z1)])])
    a = np.arange(CIRCLE_SIDES)
    b = np.roll(a, -1)
    top = a + CIRCLE_SIDES
    tri = np.vstack([np.column_stack([a, top, b]), np.column_stack([b, top, b + CIRCLE_SIDES])])
    return points, tri


def wall_geometry(state, wall_kinds):
    """(points, triangles, wall index per triangle) of the punches (discs) and the die (open cylinder).
    Without a die the punch discs span the bed's radial extent."""
    extent = state.die_radius if state.die_radius > 0 else float(np.max(state.particles.r_perp) + state.radii.max())
    pieces = []
    for index, (name, kind) in enumerate(zip(state.wall_names, wall_kinds)):
        if kind == "cylinder":
            pieces.append((*_tube(state.die_radius, state.lower_z, state.upper_z), index))
        elif name == "lower_punch":
            pieces.append((*_disc(state.lower_z, extent, flip=False), index))
        elif name == "upper_punch":
            pieces.append((*_disc(state.upper_z, extent, flip=True), index))
    points, triangles, walls, offset = [], [], [], 0
    for p, tri, index in pieces:
        points.append(p)
        triangles.append(tri + offset)
        walls.append(np.full(len(tri), index, np.int32))
        offset += len(p)
    if not pieces:
        return np.zeros((0, 3)), np.zeros((0, 3), int), np.zeros(0, np.int32)
    return np.vstack(points), np.vstack(triangles), np.concatenate(walls)


def walls_polydata(state, wall_kinds, values: dict | None = None):
    vtk, ns = _vtk()
    points, triangles, walls = wall_geometry(state, wall_kinds)
    poly = vtk.vtkPolyData()
    poly.SetPoints(_points(vtk, ns, points))
    poly.SetPolys(_cells(vtk, ns, triangles, 3))
    w = state.walls
    wall_force = np.bincount(w.wall.astype(np.int64), w.force, minlength=len(state.wall_names))
    poly.GetCellData().AddArray(_array(ns, walls, "wall"))
    poly.GetCellData().AddArray(_array(ns, wall_force[walls] if walls.size else np.zeros(0), "force"))
    _field_data(ns, poly, _values_of(state, values))
    return poly


def _write(poly, path):
    vtk, _ = _vtk()
    writer = vtk.vtkXMLPolyDataWriter()
    writer.SetFileName(path)
    writer.SetInputData(poly)
    writer.SetDataModeToAppended()
    writer.EncodeAppendedDataOff()     # raw binary, zlib-compressed blocks
    if writer.Write() != 1:
        raise OSError(f"VTK could not write {path}")


def parse_records(text: str | None, n_records: int) -> list[int]:
    """'all' (or None), 'a:b[:c]' or a comma list of record indices (negative counts from the end)."""
    if text is None or text == "all":
        return list(range(n_records))

    def integer(item: str) -> int:
        try:
            return int(item)
        except ValueError:
            raise ValueError(f"--records {text!r}: give 'all', a:b[:c] or a comma list of record indices "
                             f"(integers)") from None

    if ":" in text:
        parts = [integer(x) if x else None for x in text.split(":")]
        if len(parts) > 3:
            raise ValueError(f"records {text!r}: use a:b or a:b:c")
        return list(range(n_records))[slice(*parts)]
    chosen = []
    for item in text.split(","):
        k = integer(item)
        k = k + n_records if k < 0 else k
        if not 0 <= k < n_records:
            raise ValueError(f"record {item} out of range: the recording has {n_records} records")
        chosen.append(k)
    return chosen


class VtkWriter:
    """The VTK files of each record written as it comes, the .pvd collections at close().

    What the collections name (collection_records): the records whose four files were all written, each once
    and in record order, whatever order they came in (a record given twice is written twice to the same files;
    a series closed early, by an error or an interrupt part-way through a record, leaves that record's files
    unnamed). RUN.pvd names every one of them at its step; RUN_rho.pvd and RUN_travel.pvd, whose time must
    increase, those whose value exceeds every lower record's among them: the loading branch."""

    def __init__(self, directory: str, name: str):
        os.makedirs(directory, exist_ok=True)
        self.directory, self.name = directory, name
        self._records = {}     # record -> its time values, once its four files are written

    def write(self, state, fields: dict, values: dict, wall_kinds):
        polys = (particles_polydata(state, values=values, fields=fields), contacts_polydata(state, values),
                 wall_contacts_polydata(state, values), walls_polydata(state, wall_kinds, values))
        self._records.pop(state.record, None)       # its files are being overwritten
        for label, poly in zip(PARTS, polys):
            _write(poly, os.path.join(self.directory, self._filename(label, state.record)))
        self._records[state.record] = {axis: values[axis] for axis in TIME_AXES}

    def collection_path(self, axis: str = "step") -> str:
        suffix = {"step": "", "rho": "_rho", "punch_travel": "_travel"}[axis]
        return os.path.join(self.directory, f"{self.name}{suffix}.pvd")

    def collection_records(self, axis: str = "step") -> list[int]:
        """The records the collection of a time axis names (the class's rule)."""
        records = sorted(self._records)
        if axis == "step":
            return records
        kept, highest = [], -np.inf
        for k in records:
            if self._records[k][axis] > highest:      # a NaN never rises
                kept.append(k)
                highest = self._records[k][axis]
        return kept

    def close(self):
        for axis in TIME_AXES:
            root = ElementTree.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
            collection = ElementTree.SubElement(root, "Collection")
            for k in self.collection_records(axis):
                time = self._records[k][axis]
                for part, label in enumerate(PARTS):
                    ElementTree.SubElement(collection, "DataSet", timestep=repr(float(time)) if axis != "step" else
                                           str(int(time)), group="", part=str(part), name=label,
                                           file=self._filename(label, k))
            ElementTree.ElementTree(root).write(self.collection_path(axis), xml_declaration=True, encoding="utf-8")

    @staticmethod
    def _filename(label: str, record: int) -> str:
        return f"{label}_{record:05d}.vtp"

