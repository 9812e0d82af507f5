#pragma once
#include "core/Collider.hpp"
#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/relax/Convergence.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace compacta {

// Small pieces the static solvers share (NewtonRelaxation, FireRelaxation, LbfgsRelaxation).

// Wall time since construction, for the per-part timings of RelaxationStats.
class Stopwatch {
public:
    Stopwatch() : start_(std::chrono::steady_clock::now()) {}
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }
private:
    std::chrono::steady_clock::time_point start_;
};

// Mean sphere radius (0 for an empty scene): the unit of every solver's displacement cap.
inline double meanRadiusOf(const Scene& scene) {
    double sum = 0.0;
    for (const Sphere& s : scene.spheres) sum += s.radius;
    return scene.spheres.empty() ? 0.0 : sum / scene.spheres.size();
}

// Energy and gradient at the current positions, timed into stats.assemblySeconds.
inline EnergyModel::Evaluation evaluateTimed(const EnergyModel& energy, const Scene& scene, Eigen::VectorXd& gradient,
                                             RelaxationStats& stats) {
    const Stopwatch t;
    const EnergyModel::Evaluation ev = energy.evaluate(scene, gradient);
    stats.assemblySeconds += t.seconds();
    ++stats.energyEvaluations;
    return ev;
}

// Largest displacement of any particle in a stacked (3N) displacement vector.
inline double largestParticleStep(const Eigen::VectorXd& p) {
    double worst2 = 0.0;
    for (Eigen::Index i = 0; i < p.size() / 3; ++i) worst2 = std::max(worst2, p.segment<3>(3 * i).squaredNorm());
    return std::sqrt(worst2);
}

// Tells a solve that has stopped getting anywhere from a slow one, so a failure costs a window of
// iterations instead of the whole budget (at 40k spheres a FIRE budget is ~10^6 steps, and the punch
// controller retries a failed step six times). Progress is a new low of the energy by more than its
// round-off (a relative 1e-12; a sum of ~1e5 positive terms carries ~1e-14), or a residual below half the
// one at the last progress. A solve stuck at its round-off floor (tol below it) makes neither: its energy
// stays flat and its residual noise rarely halves. Slow legitimate solves keep lowering the energy: a
// jammed rearrangement descends a staircase, an unjammed tail loses a decade per few thousand FIRE steps
// (studies/performance.md).
class ProgressWatch {
public:
    explicit ProgressWatch(long window) : window_(window) {}
    // True when the last `window` iterations made no progress.
    bool stalled(long iteration, double energy, double residual) {
        bestResidual_ = std::min(bestResidual_, residual);
        if (energy < bestEnergy_ - 1e-12 * std::abs(bestEnergy_) || residual < 0.5 * markResidual_) {
            bestEnergy_ = std::min(bestEnergy_, energy);
            markResidual_ = residual;
            mark_ = iteration;
        }
        return iteration - mark_ >= window_;
    }
    long window() const { return window_; }
    // The lowest residual seen: where a stalled solve's round-off floor lies (a tol below it is unreachable).
    double bestResidual() const { return bestResidual_; }

private:
    long window_;
    long mark_ = 0;
    double bestEnergy_ = std::numeric_limits<double>::infinity();
    double markResidual_ = std::numeric_limits<double>::infinity();
    double bestResidual_ = std::numeric_limits<double>::infinity();
};

// The scene's collider, which every static solver refreshes after moving particles.
inline Collider& colliderOf(Scene& scene, const char* solver) {
    Collider* collider = scene.findEngine<Collider>();
    if (!collider)
        throw InputError(std::string(solver) +
                         " needs a collider in scene.engines (e.g. NeighbourCollider)");
    return *collider;
}

// After particles moved: refresh the candidates (timed into stats), rebind the energy's laws if they
// changed. True when the collider rebuilt its lists.
inline bool refreshCandidates(Scene& scene, Collider& collider, EnergyModel& energy, RelaxationStats& stats) {
    const Stopwatch t;
    const bool rebuilt = collider.refresh(scene);
    if (rebuilt) ++stats.colliderRebuilds;
    stats.colliderSeconds += t.seconds();
    if (!energy.isBoundTo(scene)) energy.bind(scene, contactModelOf(scene));
    return rebuilt;
}

// The end of a converged solve (every static solver): the statistics of its last evaluation (forces back in
// newtons), the contact lists of the final positions, and the stats stored in the scene.
inline void finishSolve(Scene& scene, RelaxationStats& stats, const EnergyModel::Evaluation& ev, double forceUnit,
                        const Stopwatch& total) {
    stats.converged = true;
    stats.jammed = !ev.unjammed;
    stats.residual = relativeResidual(ev);
    stats.meanForce = ev.meanForce * forceUnit;  // [N]
    stats.maxOverlapRatio = ev.maxOverlapRatio;
    evaluateContacts(scene);
    stats.seconds = total.seconds();
    scene.relaxation = stats;
}

}  // namespace compacta
