#include "pkg/relax/GradientFlowRelaxation.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/MatrixFreeSolve.hpp"
#include "pkg/relax/SolverSupport.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace compacta {

namespace {
}  // namespace

GradientFlowRelaxation::GradientFlowRelaxation(Params p, std::string label)
    : Engine(std::move(label)), params_(p), energy_(p.forceThreshold) {
    checkParameters(p, "GradientFlowRelaxation");
}

void GradientFlowRelaxation::run(Scene& scene) {
    const std::size_t n = scene.spheres.size();
    MatrixFreeSolve solve(scene, energy_, "GradientFlowRelaxation", params_, kLimits, "gradient-flow steps",
                          "raise max_iterations");
    RelaxationStats& stats = solve.stats;
    const double meanRadius = meanRadiusOf(scene);
    const double maxStep = params_.maxStep * meanRadius;

    Eigen::VectorXd g, x0(3 * static_cast<Eigen::Index>(n));
    auto evaluate = [&] { return solve.evaluate(g); };
    EnergyModel::Evaluation ev = evaluate();

    double dt = 0.0;  // [m/N] x unit mobility: the Euler step, from the stiffest particle
    auto updateTimeStep = [&] {
        const double k = solve.largestStiffness(stiffness_);
        dt = k > 0.0 ? params_.dtScale / k : std::numeric_limits<double>::infinity();  // inf: the cap governs
    };
    updateTimeStep();
    long sinceUpdate = 0;

    while (true) {
        if (solve.done(ev, params_.tol)) break;
        if (solve.stiffnessStale() || sinceUpdate >= params_.stiffnessEvery) {
            updateTimeStep();
            sinceUpdate = 0;
        }
        const double longest = dt * largestParticleStep(g);
        const double h = longest > maxStep ? maxStep / largestParticleStep(g) : dt;  // uniform scaling: same path

        for (std::size_t i = 0; i < n; ++i) x0.segment<3>(3 * i) = scene.spheres[i].position;
        const double e0 = ev.energy;
        // Round-off of the energy, as LbfgsRelaxation estimates it (sum of terms, cancellation in each overlap).
        const double noise = 1e-13 * std::abs(e0) + 1e-14 * 2.0 * meanRadius * ev.meanForce * ev.forceContacts;
        for (std::size_t i = 0; i < n; ++i) scene.spheres[i].position = x0.segment<3>(3 * i) - h * g.segment<3>(3 * i);
        solve.refresh();
        ev = evaluate();
        if (!ev.finite || ev.energy > e0 + noise) {
            // The stiffness grew within the step (contacts closed): undo it and halve dt until the next update.
            for (std::size_t i = 0; i < n; ++i) scene.spheres[i].position = x0.segment<3>(3 * i);
            solve.refresh();
            ev = evaluate();
            dt = 0.5 * std::min(dt, h);
            if (!(dt * largestParticleStep(g) > 1e-300 * meanRadius))
                throw ConvergenceError(solve.step(), relativeResidual(ev),
                                       "gradient flow: no downhill Euler step (bug?)");
            continue;
        }
        ++stats.iterations;
        ++sinceUpdate;
        if (solve.debug() && stats.iterations % 10000 == 0)
            std::fprintf(stderr, "flow %d res %.3e nF %d E %.9e h %.3e rebuilds %d\n", stats.iterations,
                         relativeResidual(ev), ev.forceContacts, ev.energy, h, stats.colliderRebuilds);
    }

    solve.finish(ev);
}

}  // namespace compacta
