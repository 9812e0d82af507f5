#pragma once
#include "core/Engine.hpp"
#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/EnergyModel.hpp"
#include "pkg/relax/SolverParameters.hpp"

#include <optional>
#include <string>
#include <vector>

namespace compacta {

class Scene;

// The quasi-static reference: overdamped gradient flow dx/dt = -grad Pi (unit mobility) from the state the
// boundary move left, integrated by explicit Euler until the same criterion as the other solvers
// (pkg/relax/Convergence.hpp). The minimum it ends in is, by definition, the one an overdamped, inertia-free
// bed reaches; the other solvers (L-BFGS, FIRE, Newton) take longer steps or carry momentum and can end in
// another basin. It is slow (gradient descent at a step set by the stiffest particle), so it is meant for
// checking the others on small beds (bench/path_study.py), not for production runs.
//
// Steps. dt = dtScale / k_max, k_max the largest particle stiffness (sum of F' over its contacts): explicit
// Euler is stable for dt < 2 / lambda_max and lambda_max <= 2 k_max up to the small geometric term. The whole
// step is scaled down so no particle moves more than maxStep R: a uniform scaling changes only the speed
// along the flow, not the path. A step that raises the energy beyond its round-off is undone and retried at
// half the time step (the stiffness grew within the step); the energy of an accepted step never rises.
class GradientFlowRelaxation final : public Engine {
public:
    struct Params {
        double tol = kDefaultTolerance;    // |r|_inf / f_mean at convergence (as the other solvers)
        std::optional<long> maxIterations;  // Euler steps per scene step before ConvergenceError; none: automatic
        double forceThreshold = 1e-9;      // gamma/(2R) above which a contact counts in f_mean; none: unjammed
        double maxStep = 0.01;             // [R] largest displacement of any particle in one Euler step
        double dtScale = 0.5;              // time step in units of 1 / k_max
        int stiffnessEvery = 10;           // Euler steps between updates of k_max (and after collider rebuilds)
        std::optional<long> stallWindow;   // steps without progress before ConvergenceError; none: automatic

        // The one declaration of these fields (core/Parameters.hpp). dt k_max <= 1 keeps dt lambda_max <= 2,
        // the edge of explicit Euler's stability (lambda_max <= 2 k_max).
        template <class Visitor>
        static void declare(Visitor& v) {
            declareSolverFields<Params>(v);
            v(&Params::dtScale, "dt_scale", Range::openClosed(0.0, 1.0), "Euler time step in units of 1 / k_max");
            v(&Params::stiffnessEvery, "stiffness_every", Range::atLeast(1),
              "Euler steps between updates of k_max (and after collider rebuilds)");
            declareStallWindow<Params>(v);
        }
    };
    explicit GradientFlowRelaxation(Params p, std::string label = "");
    // kLimits.budget(N), the budget when Params::maxIterations is unset: max(2 000 000, 250 N) Euler steps per scene step, ten times
    // FIRE's (gradient descent near jamming needs ~1/(dt lambda_min) steps).
    // kLimits.stallWindow(N), when Params::stallWindow is unset: max(200 000, 20 N).
    static constexpr AutomaticLimits kLimits{2000000, 250, 200000, 20};
    void run(Scene& scene) override;
    const char* typeName() const override { return "GradientFlowRelaxation"; }
    const Params& params() const { return params_; }

private:
    Params params_;
    EnergyModel energy_;
    std::vector<double> stiffness_;  // per particle, scratch of the time-step rule
};

}  // namespace compacta
