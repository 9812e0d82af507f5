#pragma once
#include "core/Engine.hpp"
#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/EnergyModel.hpp"
#include "pkg/relax/SolverParameters.hpp"

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace compacta {

class Scene;

// Brings the bed to static equilibrium at the walls' current positions by minimizing the energy with
// limited-memory BFGS (Nocedal, Math. Comp. 35, 773, 1980; the two-loop recursion of Nocedal & Wright,
// Numerical Optimization, algorithm 7.4) and a backtracking line search. A third method behind the same
// interface as NewtonRelaxation and FireRelaxation: same energy (EnergyModel), same criterion
// (pkg/relax/Convergence.hpp), same RelaxationStats.
//
// Why: FIRE spends most of a compaction crossing the soft modes of the jamming onset and of the
// rearrangements after it, at a time step set by the stiffest contact (studies/performance.md); the curvature
// pairs of L-BFGS scale the step along soft directions, and an iteration costs one energy evaluation like a
// FIRE step plus 4 m vector passes.
//
// Steps. Every trial step is scaled so no particle moves more than maxStep R (the collider is refreshed
// after every move, as FIRE does). The line search accepts a step on Armijo's condition; once the energy
// change is below its round-off (near convergence of a squeezed bed |dE| ~ |r|^2/k is far below 1e-14 E), it
// accepts a step whose directional derivative did not grow in magnitude, and backtracks otherwise. A
// direction that is not downhill, or one whose step had to shrink a thousandfold, clears the curvature
// history; such a failure of the steepest-descent direction ends the solve with a ConvergenceError.
class LbfgsRelaxation final : public Engine {
public:
    struct Params {
        double tol = kDefaultTolerance;    // |r|_inf / f_mean at convergence (as the other solvers)
        std::optional<int> maxIterations;  // iterations per scene step before ConvergenceError; none: kLimits.budget(N)
        double forceThreshold = 1e-9;      // gamma/(2R) above which a contact counts in f_mean; none: unjammed
        double maxStep = 0.05;             // [R] largest displacement of any particle in one step
        int memory = 8;                    // curvature pairs kept
        double armijo = 1e-4;              // sufficient-decrease constant c1
        std::optional<int> stallWindow;    // iterations without progress before ConvergenceError; none: automatic

        // The one declaration of these fields (core/Parameters.hpp).
        template <class Visitor>
        static void declare(Visitor& v) {
            declareSolverFields<Params>(v);
            v(&Params::memory, "memory", Range::closed(1, 100), "curvature pairs kept");
            v(&Params::armijo, "armijo", Range::open(0.0, 0.5), "sufficient-decrease constant c1 of the line search");
            declareStallWindow<Params>(v);
        }
    };
    explicit LbfgsRelaxation(Params p, std::string label = "");
    // kLimits.budget(N), the budget when Params::maxIterations is not set: FireRelaxation's, max(1 000 000, 25 N) iterations per
    // scene step (the worst L-BFGS increments measured are shorter than FIRE's: on the 6k bed 20 627 against
    // 51 528 at m = 1, 17 702 against 94 245 at m = 10; a solve that gets nowhere ends at the stall window).
    // kLimits.stallWindow(N), when Params::stallWindow is not set: FireRelaxation's rule, max(20 000, 2 N).
    static constexpr AutomaticLimits kLimits{1000000, 25, 20000, 2};  // FireRelaxation's
    void run(Scene& scene) override;
    const char* typeName() const override { return "LbfgsRelaxation"; }
    const Params& params() const { return params_; }

private:
    // Direction -H g from the two-loop recursion over the stored pairs; h0 scales the initial inverse Hessian.
    void direction(const Eigen::VectorXd& g, double h0, Eigen::VectorXd& d);
    void clearHistory() { stored_ = 0; }

    Params params_;
    EnergyModel energy_;
    std::vector<double> stiffness_;        // per particle, scratch of the initial scaling
    std::vector<Eigen::VectorXf> s_, y_;   // ring buffer of curvature pairs, single precision (LbfgsKernels)
    std::vector<double> rho_, alpha_, yy_;  // 1/(s.y), the recursion's coefficients, y.y
    int newest_ = -1, stored_ = 0;
};

}  // namespace compacta
