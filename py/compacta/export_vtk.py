"""ParaView output of a recording: per record the particles, the contact network and the walls as VTK
PolyData files (written by VTK's own XML writers, python3-vtk9), and one .pvd collection that opens them
all as a time series.

    compacta export run.h5 --vtk out/      # then: paraview out/run.pvd

Per record k (files named by k):

- particles_k.vtp: one vertex per particle with point data radius [m], contacts (non-zero contacts, SPEC
  section 5's eps_tol), overlap_sum [m] (sum of the contacts' overlap gamma), force_sum [N] (sum of contact
  force magnitudes), net_force [N] (magnitude of the vector sum of the contact forces: the equilibrium
  residual), q6 (Steinhardt q6 over geometric neighbours, compacta.stats.structure), local_density and
  cell_volume [m^3] (the Laguerre cell, compacta.stats.laguerre; local_density NaN for a hidden sphere), bulk
  and rattler (0/1; compacta.stats.coordination's definitions). Show them as spheres with ParaView's Glyph filter
  (Sphere, scale array radius, scale factor 2: the glyph source has radius 0.5).
- contacts_k.vtp: the pair contacts as lines between particle centres, cell data force [N],
  contact_radius [m], overlap [m], strong (0/1: force above the mean non-zero force).
- walls_k.vtp: the punches as discs and the die as an open cylinder, cell data wall (index into the
  recording's wall names) and force [N] (sum of the wall's contact forces).

Field data of every file: step, record, rho, sigma_upper, sigma_lower, die_pressure. The .pvd time is the
scene step (monotonic even when the density is not).
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ElementTree

import numpy as np

PARTS = ("particles", "contacts", "walls")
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


def _field_data(numpy_support, poly, state):
    for name, value in (("step", state.step), ("record", state.record if state.record is not None else -1),
                        ("rho", state.rho), ("sigma_upper", state.sigma_upper),
                        ("sigma_lower", state.sigma_lower), ("die_pressure", state.die_pressure)):
        poly.GetFieldData().AddArray(_array(numpy_support, np.array([value], float), name))


def particles_polydata(state, order: bool = True, cells: bool = True):
    """The particles of a State as vtkPolyData (vertices with the point data listed in the module doc)."""
    vtk, ns = _vtk()
    poly = vtk.vtkPolyData()
    poly.SetPoints(_points(vtk, ns, state.positions))
    poly.SetVerts(_cells(vtk, ns, np.arange(state.n), 1))
    p = state.particles
    data = poly.GetPointData()
    for name, values in (("radius", p.radius), ("contacts", p.contacts.astype(np.int32)),
                         ("overlap_sum", p.overlap_sum), ("force_sum", p.force_sum),
                         ("net_force", p.net_force_magnitude), ("bulk", state.bulk),
                         ("rattler", state.rattlers)):
        data.AddArray(_array(ns, values, name))
    if order:
        data.AddArray(_array(ns, state.q6, "q6"))
    if cells:
        data.AddArray(_array(ns, p.local_density, "local_density"))
        data.AddArray(_array(ns, p.cell_volume, "cell_volume"))
    _field_data(ns, poly, state)
    return poly


def contacts_polydata(state):
    """The pair contacts of a State as lines between the particle centres."""
    vtk, ns = _vtk()
    poly = vtk.vtkPolyData()
    poly.SetPoints(_points(vtk, ns, state.positions))
    pairs = state.pairs
    poly.SetLines(_cells(vtk, ns, np.column_stack([pairs.i, pairs.j]), 2))
    data = poly.GetCellData()
    for name, values in (("force", pairs.force), ("contact_radius", pairs.contact_radius),
                         ("overlap", pairs.overlap), ("strong", state.strong)):
        data.AddArray(_array(ns, values, name))
    _field_data(ns, poly, state)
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


def walls_polydata(state, wall_kinds):
    vtk, ns = _vtk()
    points, triangles, walls = wall_geometry(state, wall_kinds)
    poly = vtk.vtkPolyData()
    poly.SetPoints(_points(vtk, ns, points))
    poly.SetPolys(_cells(vtk, ns, triangles, 3))
    w = state.walls
    wall_force = np.bincount(w.wall.astype(np.int64), w.force, minlength=len(state.wall_names))
    poly.GetCellData().AddArray(_array(ns, walls, "wall"))
    poly.GetCellData().AddArray(_array(ns, wall_force[walls] if walls.size else np.zeros(0), "force"))
    _field_data(ns, poly, state)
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
    if ":" in text:
        parts = [int(x) if x else None for x in text.split(":")]
        if len(parts) > 3:
            raise ValueError(f"records {text!r}: use a:b or a:b:c")
        return list(range(n_records))[slice(*parts)]
    chosen = []
    for item in text.split(","):
        k = int(item)
        k = k + n_records if k < 0 else k
        if not 0 <= k < n_records:
            raise ValueError(f"record {item} out of range: the recording has {n_records} records")
        chosen.append(k)
    return chosen


def export(rec, directory, records=None, order: bool = True, name: str | None = None, cells: bool = True) -> str:
    """Write the VTK files of the chosen records (list of indices; None: all) into directory and the
    .pvd collection that names them; returns the .pvd path. rec: an open Recording or a path."""
    from . import recording as recording_module
    owned = isinstance(rec, (str, os.PathLike))
    rec = recording_module.open(rec) if owned else rec
    try:
        for field in ("positions", "contacts", "walls", "punch"):
            if not rec.has(field):
                raise recording_module.RecordingError(
                    f"{rec.path}: VTK export needs the '{field}' field (recorded: {', '.join(rec.fields)})")
        chosen = list(range(len(rec))) if records is None else [rec._index(k) for k in records]
        if not chosen:
            raise ValueError(f"{rec.path}: no records to export")
        os.makedirs(directory, exist_ok=True)
        name = name or os.path.splitext(os.path.basename(rec.path))[0]
        root = ElementTree.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
        collection = ElementTree.SubElement(root, "Collection")
        for k in chosen:
            state = rec[k]
            polys = (particles_polydata(state, order=order, cells=cells), contacts_polydata(state),
                     walls_polydata(state, rec.wall_kinds))
            for part, (label, poly) in enumerate(zip(PARTS, polys)):
                filename = f"{label}_{k:05d}.vtp"
                _write(poly, os.path.join(directory, filename))
                ElementTree.SubElement(collection, "DataSet", timestep=str(state.step), group="", part=str(part),
                                       name=label, file=filename)
        pvd = os.path.join(directory, f"{name}.pvd")
        ElementTree.ElementTree(root).write(pvd, xml_declaration=True, encoding="utf-8")
        return pvd
    finally:
        if owned:
            rec.close()
