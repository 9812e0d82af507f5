#include "pkg/relax/LbfgsRelaxation.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/FireRelaxation.hpp"
#include "pkg/relax/LbfgsKernels.hpp"
#include "pkg/relax/MatrixFreeSolve.hpp"
#include "pkg/relax/SolverSupport.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace compacta {

namespace {
void readPositions(const Scene& scene, Eigen::VectorXd& x) {
    for (std::size_t i = 0; i < scene.spheres.size(); ++i) x.segment<3>(3 * i) = scene.spheres[i].position;
}

void writePositions(const Eigen::VectorXd& x0, double step, const Eigen::VectorXd& d, Scene& scene) {
    for (std::size_t i = 0; i < scene.spheres.size(); ++i)
        scene.spheres[i].position = x0.segment<3>(3 * i) + step * d.segment<3>(3 * i);
}
}  // namespace

LbfgsRelaxation::LbfgsRelaxation(Params p, std::string label)
    : Engine(std::move(label)), params_(p), energy_(p.forceThreshold) {
    checkParameters(p, "LbfgsRelaxation");
}

void LbfgsRelaxation::direction(const Eigen::VectorXd& g, double h0, Eigen::VectorXd& d) {
    // Each update is fused with the next pair's dot product, so d is swept once a pair.
    const int m = params_.memory;
    const std::size_t size = static_cast<std::size_t>(g.size());
    auto pair = [&](int k) { return (newest_ - k + m) % m; };  // k = 0: the newest pair
    d = g;
    if (stored_ > 0) {
        double dot = lbfgs::dot(s_[pair(0)].data(), d.data(), size);
        for (int k = 0; k < stored_; ++k) {  // newest to oldest: d -= alpha_i y_i
            const int i = pair(k);
            alpha_[i] = rho_[i] * dot;
            dot = lbfgs::axpyThenDot(alpha_[i], y_[i].data(), k + 1 < stored_ ? s_[pair(k + 1)].data() : nullptr,
                                     d.data(), size);
        }
    }
    d *= h0;
    if (stored_ > 0) {
        double dot = lbfgs::dot(y_[pair(stored_ - 1)].data(), d.data(), size);
        for (int k = stored_ - 1; k >= 0; --k) {  // oldest to newest: d += (alpha_i - beta_i) s_i
            const int i = pair(k);
            const double c = alpha_[i] - rho_[i] * dot;
            dot = lbfgs::axpyThenDot(-c, s_[i].data(), k > 0 ? y_[pair(k - 1)].data() : nullptr, d.data(), size);
        }
    }
    d = -d;
}

void LbfgsRelaxation::run(Scene& scene) {
    const std::size_t n = scene.spheres.size();
    MatrixFreeSolve solve(scene, energy_, "LbfgsRelaxation", params_, kLimits, "L-BFGS iterations",
                          "raise max_iterations or use FireRelaxation");
    RelaxationStats& stats = solve.stats;
    auto refresh = [&] { solve.refresh(); };
    const Eigen::Index dofs = 3 * static_cast<Eigen::Index>(n);
    const double meanRadius = meanRadiusOf(scene);
    const double maxStep = params_.maxStep * meanRadius;

    const int m = params_.memory;
    if (static_cast<int>(s_.size()) != m || s_[0].size() != dofs) {  // memory >= 1 (checkParams)
        s_.assign(m, Eigen::VectorXf::Zero(dofs));
        y_.assign(m, Eigen::VectorXf::Zero(dofs));
        rho_.assign(m, 0.0);
        alpha_.assign(m, 0.0);
        yy_.assign(m, 0.0);
    }
    clearHistory();

    Eigen::VectorXd g, gOld, d, x0(dofs);
    auto evaluate = [&] { return solve.evaluate(g); };
    EnergyModel::Evaluation ev = evaluate();

    while (true) {
        if (solve.done(ev, params_.tol)) break;

        // Initial inverse-Hessian scale: s.y / y.y of the newest pair, else the stiffest particle's 1/k.
        double h0;
        if (stored_ > 0) {
            h0 = 1.0 / (rho_[newest_] * yy_[newest_]);
        } else {
            const double k = solve.largestStiffness(stiffness_);
            h0 = k > 0.0 ? 1.0 / k : 1.0;  // no stiffness: the displacement cap sets the step
        }
        direction(g, h0, d);
        double slope = g.dot(d);
        if (!(slope < 0.0)) {  // not downhill (round-off in a stale history): steepest descent
            clearHistory();
            d = -h0 * g;
            slope = g.dot(d);
        }
        const double longest = largestParticleStep(d);
        double t = longest > maxStep ? maxStep / longest : 1.0;

        readPositions(scene, x0);
        gOld = g;
        const double e0 = ev.energy;
        // Round-off of the energy: of the sum (~1e5 positive terms), and of every overlap gamma = r_i + r_j - d,
        // which cancels to ~eps 2R absolute, i.e. ~eps 2R F per contact: near onset (gamma/2R ~ 1e-9) that
        // is a relative 1e-7 of the energy, far above the decrease a converging step can show.
        const double noise = 1e-13 * std::abs(e0) + 1e-14 * 2.0 * meanRadius * ev.meanForce * ev.forceContacts;
        bool accepted = false;
        // A direction whose step must shrink a thousandfold is a bad one (a stale history): better to clear
        // the history than to accept a step of nothing, which the round-off branch below would.
        const double shortest = 1e-3 * t;
        while (t >= shortest) {  // each pass shrinks t at least twofold
            writePositions(x0, t, d, scene);
            refresh();
            ev = evaluate();
            const double change = ev.energy - e0;
            if (ev.finite && (change <= params_.armijo * t * slope ||
                              (change <= noise && std::abs(g.dot(d)) <= std::abs(slope)))) {
                accepted = true;
                break;
            }
            // Quadratic interpolation of the energy along d, kept within [0.1, 0.5] of the last step.
            const double quadratic = ev.finite ? -slope * t * t / (2.0 * (change - slope * t)) : 0.1 * t;
            t = std::clamp(quadratic, 0.1 * t, 0.5 * t);
        }
        ++stats.iterations;
        if (!accepted) {
            writePositions(x0, 0.0, d, scene);
            refresh();
            ev = evaluate();
            if (stored_ == 0)  // steepest descent, and from this state it will fail again: give up
                throw ConvergenceError(solve.step(), relativeResidual(ev),
                                       "the L-BFGS line search found no downhill step from the steepest-descent "
                                       "direction (round-off floor above tol?)");
            clearHistory();
            continue;
        }
        // Curvature pair; skipped when s.y is not safely positive (a region of negative curvature).
        const int next = (newest_ + 1) % m;
        // s.y and y.y of the single-precision copies the recursion uses, so each pair is consistent.
        for (Eigen::Index j = 0; j < dofs; ++j) {
            s_[next][j] = static_cast<float>(t * d[j]);
            y_[next][j] = static_cast<float>(g[j] - gOld[j]);
        }
        const std::size_t size = static_cast<std::size_t>(dofs);
        const float *sv = s_[next].data(), *yv = y_[next].data();
        const double sy = lbfgs::dot(sv, yv, size), yy = lbfgs::dot(yv, yv, size), ss = lbfgs::dot(sv, sv, size);
        if (sy > 1e-6 * std::sqrt(ss * yy)) {  // float pairs: s.y resolved to ~1e-7 of |s||y|
            yy_[next] = yy;
            rho_[next] = 1.0 / sy;
            newest_ = next;
            stored_ = std::min(stored_ + 1, m);
        }
        if (solve.debug() && stats.iterations % 1000 == 0)
            std::fprintf(stderr, "lbfgs %d evals %ld res %.3e nF %d E %.9e t %.3e stored %d rebuilds %d\n",
                         stats.iterations, stats.energyEvaluations, relativeResidual(ev), ev.forceContacts, ev.energy,
                         t, stored_, stats.colliderRebuilds);
    }

    solve.finish(ev);
}

}  // namespace compacta
