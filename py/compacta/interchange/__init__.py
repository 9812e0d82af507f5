"""Particle data for other tools: one table of per-particle fields and per-record values
(fields.py), written as extended XYZ (ASE; OVITO, ASE), LAMMPS dump text (LAMMPS, OVITO) and GSD
(HOOMD-blue's format; OVITO, freud). vtk_file writes the same fields for ParaView (compacta.export_vtk.export).

    compacta export run.h5 --xyz run.xyz --lammps run.dump --gsd run.gsd --vtk vtk/
"""
from .fields import frame_values, particle_fields, punch_travel
from .writers import FORMATS, export_records

__all__ = ["particle_fields", "frame_values", "punch_travel", "FORMATS", "export_records"]
