#include "pkg/relax/FireRelaxation.hpp"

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
// One FIRE velocity update in two passes over the vectors (the 6k bed's 3N = 20 000 doubles make each pass
// a few percent of a step): semi-implicit Euler with unit masses, v <- v + dt F, then the FIRE mixing
// v <- (1 - alpha) v + alpha |v| F/|F|, then v scaled down so no particle moves more than maxStep in dt.
void advance(const Eigen::VectorXd& g, double dt, double alpha, double maxStep, Eigen::VectorXd& v) {
    double g2 = 0.0, v2 = 0.0;
    for (Eigen::Index k = 0; k < v.size(); ++k) {
        v[k] -= dt * g[k];
        g2 += g[k] * g[k];
        v2 += v[k] * v[k];
    }
    const double mix = g2 > 0.0 ? alpha * std::sqrt(v2 / g2) : 0.0;
    const double keep = g2 > 0.0 ? 1.0 - alpha : 1.0;
    double largest2 = 0.0;
    for (Eigen::Index i = 0; i < v.size() / 3; ++i) {
        auto vi = v.segment<3>(3 * i);
        vi = keep * vi - mix * g.segment<3>(3 * i);
        largest2 = std::max(largest2, vi.squaredNorm());
    }
    const double largest = dt * std::sqrt(largest2);
    if (largest > maxStep) v *= maxStep / largest;  // cap the displacement, and the velocity with it
}

void checkParams(const FireRelaxation::Params& p) {
    checkParameters(p, "FireRelaxation");
    if (!(p.dtScale * p.dtMaxFactor <= 1.4))
        throw InputError("FireRelaxation: dt_scale * dt_max_factor must be <= 1.4 (explicit stability bound sqrt(2))");
}
}  // namespace

FireRelaxation::FireRelaxation(Params p, std::string label)
    : Engine(std::move(label)), params_(p), energy_(p.forceThreshold) {
    checkParams(p);
}

void FireRelaxation::run(Scene& scene) {
    const std::size_t n = scene.spheres.size();
    MatrixFreeSolve solve(scene, energy_, "FireRelaxation", params_, kLimits, "FIRE steps",
                          "raise max_iterations or use NewtonRelaxation");
    RelaxationStats& stats = solve.stats;
    const double maxStep = params_.maxStep * meanRadiusOf(scene);

    Eigen::VectorXd g, v = Eigen::VectorXd::Zero(3 * n), back(3 * n);
    EnergyModel::Evaluation ev = solve.evaluate(g);

    // Time-step bounds from the stiffest particle (see the header); k_max = 0 (nothing overlaps) leaves
    // dt unbounded, and the displacement cap governs.
    double dt0 = 0.0, dtMax = 0.0, dtMin = 0.0;
    auto updateTimeStep = [&](double& dt) {
        const double k = solve.largestStiffness(stiffness_);
        dt0 = k > 0.0 ? params_.dtScale / std::sqrt(k) : std::numeric_limits<double>::infinity();
        dtMax = params_.dtMaxFactor * dt0;
        dtMin = params_.dtMinFactor * dt0;
        dt = std::min(dt, dtMax);
    };
    double dt = std::numeric_limits<double>::infinity();
    updateTimeStep(dt);
    dt = dt0;
    double alpha = params_.alphaStart;
    int positive = 0;  // consecutive steps with F.v > 0

    while (true) {
        if (solve.done(ev, params_.tol)) break;
        if (solve.stiffnessStale() || (stats.iterations > 0 && stats.iterations % params_.stiffnessEvery == 0)) updateTimeStep(dt);
        if (!std::isfinite(dt))  // nothing overlaps yet somehow not in equilibrium: cannot happen (0 <= threshold)
            throw ConvergenceError(solve.step(), relativeResidual(ev),
                                   "no contact stiffness to choose a time step (bug)");

        // F = -g. Power and the FIRE state machine.
        const double power = -g.dot(v);
        bool stepBack = false;
        if (power > 0.0) {
            if (++positive > params_.nMin) {
                dt = std::min(dt * params_.fInc, dtMax);
                alpha *= params_.fAlpha;
            }
        } else {
            positive = 0;
            const bool delayed = params_.fire2 && stats.iterations < params_.initialDelay;
            if (!delayed) {
                if (!params_.fire2 || dt * params_.fDec >= dtMin) dt *= params_.fDec;
                alpha = params_.alphaStart;
            }
            if (params_.fire2) {
                back = -0.5 * dt * v;  // half a step back: the uphill overshoot
                stepBack = true;
            }
            v.setZero();
        }
        advance(g, dt, alpha, maxStep, v);
        for (std::size_t i = 0; i < n; ++i) {
            Eigen::Vector3d d = dt * v.segment<3>(3 * i);
            if (stepBack) d += back.segment<3>(3 * i);
            scene.spheres[i].position += d;
        }
        solve.refresh();
        ev = solve.evaluate(g);
        ++stats.iterations;
        if (solve.debug() && stats.iterations % 1000 == 0)
            std::fprintf(stderr, "fire %d res %.3e nF %d E %.9e dt/dt0 %.3f alpha %.3e rebuilds %d\n", stats.iterations,
                         relativeResidual(ev), ev.forceContacts, ev.energy, dt / dt0, alpha, stats.colliderRebuilds);
    }

    solve.finish(ev);
}

}  // namespace compacta
