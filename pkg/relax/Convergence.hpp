#pragma once
#include "pkg/relax/EnergyModel.hpp"

namespace compacta {

// The equilibrium criterion of SPEC 3, shared by every static solver (QuasiStaticRelaxation, FireRelaxation,
// LbfgsRelaxation) so that a tolerance means the same thing whichever method reached it.

// |r|_inf / f_mean when some contact carries force (gamma/(2R) above the EnergyModel's force threshold),
// else the largest gamma/(2R): the number a ConvergenceError and RelaxationStats::residual report.
inline double relativeResidual(const EnergyModel::Evaluation& ev) {
    return ev.forceContacts > 0 ? ev.maxResidual / ev.meanForce : ev.maxRelativeOverlap;
}

// Jammed: |r|_inf <= tol f_mean. Unjammed (no force-carrying contact): no overlap exceeds forceThreshold.
inline bool isEquilibrium(const EnergyModel::Evaluation& ev, double tol, double forceThreshold) {
    if (ev.forceContacts > 0) return ev.maxResidual <= tol * ev.meanForce;
    return ev.maxRelativeOverlap <= forceThreshold;
}

}  // namespace compacta
