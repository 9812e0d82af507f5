#pragma once
#include "pkg/relax/EnergyModel.hpp"

namespace compacta {

// The default tolerance |r|_inf / f_mean of every static solver, and so of compacta compact and the Python
// engines (exported as _compacta.DEFAULT_TOLERANCE): far above the round-off floor of the study's beds
// (studies/accuracy.md), and ~1e-11 from the exact minimum of an increment.
inline constexpr double kDefaultTolerance = 1e-9;

// The equilibrium criterion of SPEC 3, shared by every static solver (NewtonRelaxation, FireRelaxation,
// LbfgsRelaxation) so that a tolerance means the same thing whichever method reached it.

// |r|_inf / f_mean of a jammed state, the largest loaded gamma/(2R) of an unjammed one (Evaluation::unjammed):
// the number a ConvergenceError and RelaxationStats::residual report. For a law with history, gamma counts above
// the residual overlap gamma_r (the overlap that carries force).
inline double relativeResidual(const EnergyModel::Evaluation& ev) {
    return ev.unjammed ? ev.maxLoadedOverlap : ev.maxResidual / ev.meanForce;
}

// Unjammed (no loaded overlap above the force threshold or the step's contact resolution), or jammed with
// |r|_inf <= tol f_mean, f_mean over the contacts above the force threshold.
inline bool isEquilibrium(const EnergyModel::Evaluation& ev, double tol) {
    return ev.unjammed || ev.maxResidual <= tol * ev.meanForce;
}

}  // namespace compacta
