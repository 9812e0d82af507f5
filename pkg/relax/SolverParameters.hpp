#pragma once
#include "core/Parameters.hpp"

#include <algorithm>
#include <cstddef>

namespace compacta {

// The fields every static solver carries under the same names (NewtonRelaxation, FireRelaxation,
// LbfgsRelaxation, GradientFlowRelaxation), declared here once for all of them; a solver's declare() calls this
// and then declares its own fields. P is the solver's Params (maxIterations is an int, or unset for automatic).
template <class P, class Visitor>
void declareSolverFields(Visitor& v) {
    v(&P::tol, "tol", Range::open(0.0, 1.0),
      "equilibrium tolerance: |r|_inf / f_mean at convergence (the same criterion for every solver)");
    v(&P::maxIterations, "max_iterations", Range::atLeast(1),
      "iterations per scene step before ConvergenceError (None: automatic_budget(N))");
    v(&P::forceThreshold, "force_threshold", Range::open(0.0, 0.1),
      "gamma/(2R) above which a contact counts in f_mean; a state with none is unjammed");
    v(&P::maxStep, "max_step", Range::openClosed(0.0, 1.0),
      "largest displacement of any particle in one iteration, a fraction of the mean radius");
}

// A matrix-free solver's automatic iteration limits for a bed of N particles, taken when its Params leave
// maxIterations or stallWindow unset: max(floor, per particle x N) for the budget and for the stall window.
struct AutomaticLimits {
    long budgetFloor, budgetPerParticle, stallFloor, stallPerParticle;
    constexpr long budget(std::size_t n) const {
        return std::max(budgetFloor, budgetPerParticle * static_cast<long>(n));
    }
    constexpr long stallWindow(std::size_t n) const {
        return std::max(stallFloor, stallPerParticle * static_cast<long>(n));
    }
};

// The stall window of the matrix-free solvers (FIRE, L-BFGS, gradient flow), after declareSolverFields.
template <class P, class Visitor>
void declareStallWindow(Visitor& v) {
    v(&P::stallWindow, "stall_window", Range::atLeast(1),
      "iterations without progress before ConvergenceError (None: automatic_stall_window(N))");
}

}  // namespace compacta
