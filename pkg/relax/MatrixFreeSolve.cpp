#include "pkg/relax/MatrixFreeSolve.hpp"

#include "core/Collider.hpp"
#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/relax/Convergence.hpp"

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <utility>

namespace compacta {

MatrixFreeSolve::MatrixFreeSolve(Scene& scene, EnergyModel& energy, const char* solver, long budget,
                                 long stallWindow, std::string unit, std::string hint)
    : scene_(scene), energy_(energy), collider_(colliderOf(scene, solver)), step_(scene.step()), budget_(budget),
      progress_(stallWindow), unit_(std::move(unit)), hint_(std::move(hint)),
      debug_(std::getenv("COMPACTA_DEBUG") != nullptr) {
    refresh();
}

std::size_t MatrixFreeSolve::particles(const Scene& scene) { return scene.spheres.size(); }

bool MatrixFreeSolve::refresh() {
    const bool rebuilt = refreshCandidates(scene_, collider_, energy_, stats);
    if (rebuilt) stiffnessStale_ = true;
    return rebuilt;
}

double MatrixFreeSolve::largestStiffness(std::vector<double>& work) {
    const Stopwatch t;
    const double k = energy_.particleStiffness(scene_, work);
    stats.assemblySeconds += t.seconds();
    stiffnessStale_ = false;
    return k;
}

EnergyModel::Evaluation MatrixFreeSolve::evaluate(Eigen::VectorXd& gradient) {
    return evaluateTimed(energy_, scene_, gradient, stats);
}

bool MatrixFreeSolve::done(const EnergyModel::Evaluation& ev, double tol) {
    if (!ev.finite)
        throw ConvergenceError(step_, std::numeric_limits<double>::quiet_NaN(),
                               "energy or forces are not finite (check positions and parameters)");
    if (debug_ && stats.iterations % 200 == 0)  // what the unjammed test and the residual test see
        std::fprintf(stderr, "trace %ld E %.6e rmax %.6e fmean %.6e nF %d gmax %.6e gload %.6e\n",
                     long(stats.iterations), ev.energy, ev.maxResidual, ev.meanForce, ev.forceContacts,
                     ev.maxRelativeOverlap, ev.maxLoadedOverlap);
    if (isEquilibrium(ev, tol)) return true;
    scene_.pollInterrupt();  // a step at the jamming point of a large bed can run for hours
    const long iterations = stats.iterations;
    if (iterations >= budget_)
        throw ConvergenceError(step_, relativeResidual(ev), "no equilibrium after " + std::to_string(iterations) +
                                                                " " + unit_ + " (" + hint_ + ")");
    if (progress_.stalled(iterations, ev.energy, relativeResidual(ev))) {
        char lowest[32];
        std::snprintf(lowest, sizeof lowest, "%.2g", progress_.bestResidual());
        throw ConvergenceError(step_, relativeResidual(ev),
                               "no progress in the last " + std::to_string(progress_.window()) + " " + unit_ +
                                   " (energy flat, residual not halving: is tol below the round-off floor? the "
                                   "lowest |r|_inf/f_mean reached was " + lowest + "), stopped after " +
                                   std::to_string(iterations) + " " + unit_);
    }
    return false;
}

void MatrixFreeSolve::finish(const EnergyModel::Evaluation& ev) {
    finishSolve(scene_, stats, ev, energy_.forceUnit(), total_);
}

}  // namespace compacta
