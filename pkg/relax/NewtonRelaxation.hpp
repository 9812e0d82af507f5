#pragma once
#include "core/Engine.hpp"
#include "core/RelaxationStats.hpp"
#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/EnergyModel.hpp"
#include "pkg/relax/SolverParameters.hpp"
#include "pkg/relax/FireRelaxation.hpp"
#include "pkg/relax/LinearSolver.hpp"

#include <Eigen/Core>
#include <memory>

namespace compacta {

class Collider;
class Scene;

// Brings the bed to static equilibrium at the walls' current positions: minimizes the total energy by
// Newton's method on the sparse Hessian with a Levenberg-Marquardt shift (SPEC 3). The shift makes every
// step a descent step, whatever the indefinite geometric term, the rattlers' empty rows, the zero stiffness
// of contacts at onset and the rotation zero mode do to the Hessian; a bracketing line search (cubic
// interpolation, Armijo plus a weak curvature condition) picks how far to go along each step, and the shift
// rises when no point along it is acceptable. Converged when |r|_inf / f_mean <= tol, or, with no contact carrying
// force, when no overlap exceeds the force threshold. An unconverged solve throws ConvergenceError.
class NewtonRelaxation final : public Engine {
public:
    struct Params {
        double tol = kDefaultTolerance;  // |r|_inf / f_mean at convergence
        int maxIterations = 1000;       // Newton iterations per step before giving up (jamming onset needs hundreds)
        double forceThreshold = 1e-9;   // gamma/(2R) above which a contact counts in f_mean; none: unjammed
        double maxStep = 0.05;          // [R] largest displacement of any particle in one iteration
        std::string linearSolver = "cholmod";  // "cholmod" or "cg"
        bool gaussNewton = false;       // drop the negative geometric Hessian term (PSD model)
        double minShift = 1e-10;        // smallest LM shift, relative to the mean Hessian diagonal
        int fireAfter = 20;             // Newton iterations in one step before FIRE finishes it (0: never);
                                        // a stalled Newton solve (shift saturated) is handed to FIRE always
        bool lineSearch = true;         // up to 14 energy evaluations along each step (else 3)

        // The one declaration of these fields (core/Parameters.hpp).
        template <class Visitor>
        static void declare(Visitor& v) {
            declareSolverFields<Params>(v);
            v(&Params::linearSolver, "linear_solver", Choices{{"cholmod", "cg"}},
              "the Newton step's linear solve: CHOLMOD's Cholesky factorization or conjugate gradients");
            v(&Params::gaussNewton, "gauss_newton", "drop the negative geometric Hessian term (a PSD model)");
            v(&Params::minShift, "min_shift", Range::open(0.0, 1.0),
              "smallest Levenberg-Marquardt shift, relative to the mean Hessian diagonal");
            v(&Params::fireAfter, "fire_after", Range::atLeast(0),
              "Newton iterations in one step before FIRE finishes it (0: never)");
            v(&Params::lineSearch, "line_search", "up to 14 energy evaluations along each step (else 3)");
        }
    };
    explicit NewtonRelaxation(Params p, std::string label = "");
    void run(Scene& scene) override;
    const char* typeName() const override { return "NewtonRelaxation"; }
    const Params& params() const { return params_; }

private:
    struct Trial;
    double residualOf(const EnergyModel::Evaluation& ev) const;
    bool converged(const EnergyModel::Evaluation& ev) const;

    void finishWithFire(Scene& scene, const RelaxationStats& newton, double elapsed);

    Params params_;
    EnergyModel energy_;
    std::unique_ptr<FireRelaxation> fire_;  // finishes solves Newton crawls through (jamming onset)
    LinearSolver linear_;
    double shift_;  // relative LM shift, carried over from step to step
};

}  // namespace compacta
