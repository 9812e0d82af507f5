#pragma once
#include "core/RelaxationStats.hpp"
#include "pkg/relax/EnergyModel.hpp"
#include "pkg/relax/SolverParameters.hpp"
#include "pkg/relax/SolverSupport.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace compacta {

class Collider;
class Scene;

// The bookkeeping of one matrix-free static solve (FireRelaxation, LbfgsRelaxation, GradientFlowRelaxation)
// around the solver's own update rule: the scene's collider refreshed after every move, energy evaluations
// timed into the stats, the stopping tests (equilibrium by SPEC 3, the iteration budget, a stall) and
// the stats stored in the scene at the end. Built at the start of a solve, it refreshes the candidates once.
class MatrixFreeSolve {
public:
    // `solver` names the engine in an InputError (no collider), `unit` the iterations and `hint` what to try
    // instead in a ConvergenceError; `budget` and `stallWindow` are the solver's resolved iteration limits.
    MatrixFreeSolve(Scene& scene, EnergyModel& energy, const char* solver, long budget, long stallWindow,
                    std::string unit, std::string hint);
    // The same with the limits a solver's Params set (maxIterations, stallWindow), or its automatic ones.
    template <class Params>
    MatrixFreeSolve(Scene& scene, EnergyModel& energy, const char* solver, const Params& params,
                    const AutomaticLimits& automatic, std::string unit, std::string hint)
        : MatrixFreeSolve(scene, energy, solver, limit(params.maxIterations, automatic.budget(particles(scene))),
                          limit(params.stallWindow, automatic.stallWindow(particles(scene))), std::move(unit),
                          std::move(hint)) {}

    // After particles moved: the collider's candidates refreshed and the energy rebound if they changed.
    // True when the collider rebuilt its lists (the largest stiffness is then stale).
    bool refresh();
    // The largest particle stiffness k_max [N/m] (the sum of F' over its pair contacts, 2 F' over its wall
    // contacts), timed into the stats: what an explicit solver's time step follows. `work` is per-particle
    // scratch. Stale once the collider rebuilt its lists, until asked again.
    double largestStiffness(std::vector<double>& work);
    bool stiffnessStale() const { return stiffnessStale_; }
    // Energy and gradient at the current positions (gradient in the energy's force unit).
    EnergyModel::Evaluation evaluate(Eigen::VectorXd& gradient);
    // True at equilibrium; a ConvergenceError when the state is not finite, the budget is spent or the solve
    // has stalled (ProgressWatch). Called before each iteration, with the iterations so far in stats.
    bool done(const EnergyModel::Evaluation& ev, double tol);
    // The end of a converged solve: stats of the last evaluation and the contact lists stored in the scene.
    void finish(const EnergyModel::Evaluation& ev);

    long step() const { return step_; }   // the scene's step, for a solver's own ConvergenceError
    bool debug() const { return debug_; } // COMPACTA_DEBUG set: trace progress on stderr

    RelaxationStats stats;  // the solver counts its iterations here

private:
    static std::size_t particles(const Scene& scene);
    template <class T>
    static long limit(const std::optional<T>& given, long automatic) {
        return given ? static_cast<long>(*given) : automatic;
    }
    Stopwatch total_;
    Scene& scene_;
    EnergyModel& energy_;
    Collider& collider_;
    long step_;
    long budget_;
    ProgressWatch progress_;
    std::string unit_, hint_;
    bool debug_;
    bool stiffnessStale_ = true;
};

}  // namespace compacta
