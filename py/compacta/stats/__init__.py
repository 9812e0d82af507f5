"""Microstructure statistics of compaction states (SPEC section 5, doc/statistics.md), computed from arrays or
a compacta.inspection.State; compacta.analysis reads a recording and runs them over its states.

An analysis and its figures::

    from compacta import analysis, stats
    result = analysis.analyze("run.h5")         # AnalysisResult; result.json is the documented dict
    stats.write_plots(result, "plots/")         # PNG figures (imports matplotlib on first use)

The fitting pieces are usable on their own: fit_jamming, fit_pressure, fit_beta_of_m, fit_k_of_m
(compaction-curve and campaign fits with profile-likelihood intervals), fit_forces, fit_radii (maximum
likelihood) and the fabric functions; structure.summary (bond-orientational order, crystalline
fraction, layering, g(r) of one state); laguerre.LaguerreCells (the power cells of a state: local density,
pores, the local law's limit), the one piece that calls the compiled module.
"""
from .compute import ContactRadiusDistribution, Coordination, Fabric, ForceDistribution, StateCompute, Structure
from .coordination import bulk_mask, non_rattlers, nonzero_pairs, nonzero_walls
from .distributions import fit_distribution, fit_forces, fit_radii, force_model, hardening_q, radius_model
from .estimate import Estimate
from .fabric import fabric_summary, fit_expansion, projection
from .jamming import fit_beta_of_m, fit_jamming, fit_k_of_m, fit_pressure, pressure_envelope
from .lsq import FitError
from .schema import SCHEMA_NAME, SCHEMA_VERSION
from . import laguerre, lattices, structure
from .laguerre import LaguerreCells
from .structure import axial_stacking, bond_order, layered_bond_fraction, layering_profiles, radial_distribution
from .structure import summary as structure_summary


def write_plots(result, directory, max_state_figures: int = 4):
    """Write every figure of plots.py into directory (per-state ones for at most max_state_figures
    states); returns the paths."""
    from . import plots        # matplotlib is imported only when figures are wanted
    return plots.write_all(result, directory, max_state_figures)


__all__ = ["Coordination", "Fabric", "Structure", "ForceDistribution", "ContactRadiusDistribution", "StateCompute",
           "bulk_mask", "non_rattlers",
           "nonzero_pairs", "nonzero_walls", "fit_distribution", "fit_forces", "fit_radii", "force_model",
           "hardening_q", "radius_model", "Estimate", "fabric_summary", "fit_expansion", "projection",
           "fit_beta_of_m", "fit_jamming", "fit_k_of_m", "fit_pressure", "pressure_envelope", "FitError",
           "SCHEMA_NAME", "SCHEMA_VERSION", "write_plots", "laguerre", "LaguerreCells", "lattices", "structure",
           "axial_stacking", "bond_order",
           "layered_bond_fraction", "layering_profiles", "radial_distribution", "structure_summary"]
