#include "pkg/relax/NewtonRelaxation.hpp"

#include "core/Collider.hpp"
#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/SolverSupport.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>

namespace compacta {

namespace {
void gather(const Scene& scene, Eigen::VectorXd& x) {
    x.resize(3 * scene.spheres.size());
    for (std::size_t i = 0; i < scene.spheres.size(); ++i) x.segment<3>(3 * i) = scene.spheres[i].position;
}

void scatter(const Eigen::VectorXd& x, Scene& scene) {
    for (std::size_t i = 0; i < scene.spheres.size(); ++i) scene.spheres[i].position = x.segment<3>(3 * i);
}

double meanPositiveDiagonal(const Eigen::SparseMatrix<double>& h, const std::vector<int>& diagonal) {
    double sum = 0.0;
    int count = 0;
    for (int d : diagonal) {
        const double v = h.valuePtr()[d];
        if (v > 0.0) {
            sum += v;
            ++count;
        }
    }
    return count > 0 ? sum / count : 0.0;
}

}  // namespace

NewtonRelaxation::NewtonRelaxation(Params p, std::string label)
    : Engine(std::move(label)),
      params_(p),
      energy_(p.forceThreshold),
      linear_(LinearSolver::parseKind(p.linearSolver)),
      shift_(1e-6) {
    checkParameters(p, "NewtonRelaxation");
    FireRelaxation::Params f;
    f.tol = p.tol;
    f.forceThreshold = p.forceThreshold;
    fire_ = std::make_unique<FireRelaxation>(f);
}

double NewtonRelaxation::residualOf(const EnergyModel::Evaluation& ev) const { return relativeResidual(ev); }

bool NewtonRelaxation::converged(const EnergyModel::Evaluation& ev) const {
    return isEquilibrium(ev, params_.tol);
}

void NewtonRelaxation::run(Scene& scene) {
    const Stopwatch total;
    RelaxationStats stats;
    Collider* collider = &colliderOf(scene, "NewtonRelaxation");
    auto refresh = [&] { refreshCandidates(scene, *collider, energy_, stats); };
    refresh();

    const long step = scene.step();
    const double meanRadius = meanRadiusOf(scene);
    const double maxStep = params_.maxStep * meanRadius;

    Eigen::VectorXd x, g, gTrial, p;
    // Line-search evaluations per Newton direction (each one costs an energy evaluation, far less than a
    // factorization); without lineSearch only the full step and two shorter ones are tried.
    const int lsEvals = params_.lineSearch ? 14 : 3;
    const bool debug = std::getenv("COMPACTA_DEBUG") != nullptr;  // per-iteration trace on stderr
    gather(scene, x);
    EnergyModel::Evaluation ev = energy_.evaluate(scene, g);
    ++stats.energyEvaluations;
    double pdShift = 0.0;  // a shift recently found too small for a positive definite factorization

    while (true) {
        if (!ev.finite)
            throw ConvergenceError(step, std::numeric_limits<double>::quiet_NaN(),
                                   "energy or forces are not finite (check positions and parameters)");
        if (converged(ev)) break;
        scene.pollInterrupt();  // a factorization of a large bed takes seconds
        if (params_.fireAfter > 0 && stats.iterations >= params_.fireAfter)
            return finishWithFire(scene, stats, total.seconds());
        if (stats.iterations >= params_.maxIterations)
            throw ConvergenceError(step, residualOf(ev),
                                   "no equilibrium after " + std::to_string(stats.iterations) +
                                       " Newton iterations (try a smaller punch increment)");

        double scale = 0.0;
        auto assemble = [&] {
            Stopwatch assembly;
            energy_.assembleHessian(scene, params_.gaussNewton);
            if (linear_.analyzedPattern() != energy_.patternVersion())
                linear_.analyze(energy_.hessian(), energy_.patternVersion());
            stats.assemblySeconds += assembly.seconds();
            scale = meanPositiveDiagonal(energy_.hessian(), energy_.diagonal());
            if (!(scale > 0.0))
                throw ConvergenceError(step, residualOf(ev), "overlapping particles have no contact stiffness (bug)");
        };
        assemble();

        // Find a shift whose step the energy accepts.
        bool accepted = false;
        double growth = 2.0;
        while (!accepted) {
            if (shift_ > 1e12) {  // every step rejected: Newton has stalled, FIRE takes over
                shift_ = 1e-6;    // and the next step starts afresh
                return finishWithFire(scene, stats, total.seconds());
            }
            Stopwatch factor;
            const bool factored = linear_.factorize(energy_.hessian(), energy_.diagonal(), shift_ * scale);
            stats.factorSeconds += factor.seconds();
            ++stats.linearSolves;
            if (!factored) {  // shifted Hessian not positive definite: raise the shift
                pdShift = shift_;
                shift_ = std::max(shift_ * 10.0, 1e-8);
                continue;
            }
            Stopwatch solve;
            const bool solved = linear_.solve(-g, p);
            stats.solveSeconds += solve.seconds();
            if (linear_.kind() == LinearSolver::Kind::ConjugateGradient)
                stats.cgIterations += linear_.lastIterations();
            if (!solved) {
                shift_ = std::max(shift_ * 10.0, 1e-8);
                continue;
            }
            const double largest = largestParticleStep(p);
            if (largest > maxStep) p *= maxStep / largest;

            const double slope = g.dot(p);
            const Eigen::VectorXd xOld = x;
            if (!(slope < 0.0)) {  // not a descent direction (round-off at a saddle): raise the shift
                shift_ = std::max(shift_ * 10.0, 1e-8);
                continue;
            }

            // Line search on phi(a) = Pi(x + a p). phi is only piecewise smooth (candidate pairs close along
            // the ray and the quadratic model has no curvature for them), so instead of halving blindly we
            // bracket the minimum with phi and phi' = g(x + a p).p (free with every evaluation) and
            // interpolate by cubics (Nocedal & Wright, Alg. 3.5/3.6 with safeguards), stopping at the first
            // point satisfying Armijo and a weak curvature condition, or at the Newton step itself.
            const double c1 = 1e-4, c2 = 0.9;
            double aLo = 0.0, fLo = ev.energy, dLo = slope;
            double aHi = -1.0, fHi = 0.0, dHi = 0.0;  // aHi < 0: no upper bracket yet
            double alpha = 1.0;
            EnergyModel::Evaluation best;
            Eigen::VectorXd gBest;
            bool haveBest = false;
            double aBest = 0.0;
            for (int attempt = 0; attempt < lsEvals; ++attempt) {
                x = xOld + alpha * p;
                scatter(x, scene);
                refresh();
                const EnergyModel::Evaluation trial = energy_.evaluate(scene, gTrial);
                ++stats.energyEvaluations;
                const double f = trial.energy, d = gTrial.dot(p);
                const double actual = ev.energy - f;
                const double roundoff = 1e-12 * std::max(std::abs(ev.energy), std::abs(f));
                if (debug)
                    std::fprintf(stderr, "it %d res %.3e rel %.3e nF %d E %.6e dE %.3e slope %.3e d %.3e "
                                 "shift %.1e alpha %.4f step %.3e\n", stats.iterations, residualOf(ev),
                                 ev.maxRelativeOverlap, ev.forceContacts, ev.energy, actual, slope, d,
                                 shift_, alpha, alpha * largestParticleStep(p) / meanRadius);
                bool sufficient, lower;
                if (!trial.finite) {
                    sufficient = lower = false;
                } else if (std::abs(actual) <= roundoff) {
                    // Energy differences drown in round-off near equilibrium: judge by the residual.
                    sufficient = lower = trial.maxResidual < ev.maxResidual;
                } else {
                    sufficient = f <= ev.energy + c1 * alpha * slope;
                    lower = f < fLo;
                }
                if (sufficient && lower) {
                    best = trial;
                    gBest = gTrial;
                    aBest = alpha;
                    haveBest = true;
                    // Newton step taken in full while still descending, or slope flattened enough: done.
                    if ((alpha == 1.0 && d <= 0.0) || std::abs(d) <= c2 * std::abs(slope) || std::abs(actual) <= roundoff)
                        break;
                    if (aHi >= 0.0 && d * (aHi - aLo) >= 0.0) {
                        aHi = aLo; fHi = fLo; dHi = dLo;
                    }
                    aLo = alpha; fLo = f; dLo = d;
                    if (aHi < 0.0) break;  // below a = 1 everything is bracketed; no extrapolation beyond
                } else {
                    aHi = alpha; fHi = trial.finite ? f : std::numeric_limits<double>::infinity(); dHi = d;
                }
                // Next trial: minimizer of the cubic through (aLo, fLo, dLo), (aHi, fHi, dHi), safeguarded.
                const double lo = std::min(aLo, aHi), hi = std::max(aLo, aHi), width = hi - lo;
                double next = 0.5 * (aLo + aHi);
                if (std::isfinite(fHi) && std::isfinite(dHi)) {
                    const double d1 = dLo + dHi - 3.0 * (fLo - fHi) / (aLo - aHi);
                    const double disc = d1 * d1 - dLo * dHi;
                    if (disc >= 0.0) {
                        const double d2 = std::copysign(std::sqrt(disc), aHi - aLo);
                        const double cubic = aHi - (aHi - aLo) * (dHi + d2 - d1) / (dHi - dLo + 2.0 * d2);
                        if (std::isfinite(cubic)) next = cubic;
                    }
                }
                alpha = std::min(std::max(next, lo + 0.1 * width), hi - 0.1 * width);
            }
            if (haveBest) {
                accepted = true;
                if (alpha != aBest) {  // the last trial was not the accepted point: go back to it
                    x = xOld + aBest * p;
                    scatter(x, scene);
                    refresh();
                }
                ev = best;
                g.swap(gBest);
                // Stay just above the shift the factorization last needed, instead of dropping it tenfold
                // and paying a failed (indefinite) factorization on the next iteration.
                shift_ = std::max({shift_ / 10.0, params_.minShift, 2.0 * pdShift});
                pdShift *= 0.5;
                break;
            }
            if (!accepted) {
                x = xOld;
                scatter(x, scene);
                refresh();
                shift_ = std::max(shift_ * growth, 1e-8);
                growth *= 2.0;
                if (energy_.patternStale()) {
                    // A rebuild changed the candidates: assemble the Hessian on their pattern at the old point.
                    energy_.assembleHessian(scene, params_.gaussNewton);
                    linear_.analyze(energy_.hessian(), energy_.patternVersion());
                }
            }
        }
        ++stats.iterations;
    }

    finishSolve(scene, stats, ev, energy_.forceUnit(), total);
}

void NewtonRelaxation::finishWithFire(Scene& scene, const RelaxationStats& newton, double elapsed) {
    // Through a rearrangement (jamming onset) Newton's quadratic model holds only over steps much shorter
    // than the path, and FIRE's cheap steps follow the path faster; FIRE stops at the same criterion.
    const auto start = std::chrono::steady_clock::now();
    fire_->run(scene);  // throws ConvergenceError (naming the step) if it cannot converge either
    RelaxationStats s = scene.relaxation;
    s.fireIterations = s.iterations;
    s.iterations = newton.iterations;
    s.linearSolves = newton.linearSolves;
    s.cgIterations = newton.cgIterations;
    s.energyEvaluations += newton.energyEvaluations;
    s.colliderRebuilds += newton.colliderRebuilds;
    s.assemblySeconds += newton.assemblySeconds;
    s.factorSeconds = newton.factorSeconds;
    s.solveSeconds = newton.solveSeconds;
    s.colliderSeconds += newton.colliderSeconds;
    s.seconds = elapsed + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    scene.relaxation = s;
}

}  // namespace compacta
