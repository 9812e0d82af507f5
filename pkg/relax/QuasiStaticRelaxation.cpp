#include "pkg/relax/QuasiStaticRelaxation.hpp"

#include "core/Collider.hpp"
#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>

namespace compacta {

namespace {
class Stopwatch {
public:
    Stopwatch() : start_(std::chrono::steady_clock::now()) {}
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }
private:
    std::chrono::steady_clock::time_point start_;
};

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

double largestParticleStep(const Eigen::VectorXd& p) {
    double worst2 = 0.0;
    for (Eigen::Index i = 0; i < p.size() / 3; ++i) worst2 = std::max(worst2, p.segment<3>(3 * i).squaredNorm());
    return std::sqrt(worst2);
}

void checkParams(const QuasiStaticRelaxation::Params& p) {
    if (!(p.tol > 0.0 && p.tol < 1.0)) throw InputError("QuasiStaticRelaxation: tol must lie in (0, 1)");
    if (p.maxIterations < 1) throw InputError("QuasiStaticRelaxation: max_iterations must be >= 1");
    if (!(p.forceThreshold > 0.0 && p.forceThreshold < 0.1))
        throw InputError("QuasiStaticRelaxation: force_threshold must lie in (0, 0.1)");
    if (!(p.maxStep > 0.0 && p.maxStep <= 1.0))
        throw InputError("QuasiStaticRelaxation: max_step must lie in (0, 1] (fraction of the radius)");
    if (!(p.minShift > 0.0 && p.minShift < 1.0))
        throw InputError("QuasiStaticRelaxation: min_shift must lie in (0, 1)");
}
}  // namespace

QuasiStaticRelaxation::QuasiStaticRelaxation(Params p, std::string label)
    : Engine(std::move(label)),
      params_(p),
      energy_(p.forceThreshold),
      linear_(LinearSolver::parseKind(p.linearSolver)),
      shift_(1e-6) {
    checkParams(p);
}

double QuasiStaticRelaxation::residualOf(const EnergyModel::Evaluation& ev) const {
    return ev.forceContacts > 0 ? ev.maxResidual / ev.meanForce : ev.maxRelativeOverlap;
}

bool QuasiStaticRelaxation::converged(const EnergyModel::Evaluation& ev) const {
    if (ev.forceContacts > 0) return ev.maxResidual <= params_.tol * ev.meanForce;
    return ev.maxRelativeOverlap <= params_.forceThreshold;
}

void QuasiStaticRelaxation::bindIfStale(Scene& scene) {
    if (!energy_.isBoundTo(scene)) energy_.bind(scene, contactModelOf(scene));
}

void QuasiStaticRelaxation::run(Scene& scene) {
    const Stopwatch total;
    RelaxationStats stats;
    Collider* collider = scene.findEngine<Collider>();
    if (!collider)
        throw InputError("QuasiStaticRelaxation needs a collider in scene.engines (e.g. RegularTriangulationCollider)");
    auto refresh = [&] {
        const Stopwatch t;
        if (collider->refresh(scene)) ++stats.colliderRebuilds;
        stats.colliderSeconds += t.seconds();
        bindIfStale(scene);
    };
    refresh();

    const long step = scene.step();
    double meanRadius = 0.0;
    for (const Sphere& s : scene.spheres) meanRadius += s.radius;
    meanRadius = scene.spheres.empty() ? 0.0 : meanRadius / scene.spheres.size();
    const double maxStep = params_.maxStep * meanRadius;

    Eigen::VectorXd x, g, gTrial, p, hp;
    const bool debug = std::getenv("COMPACTA_DEBUG") != nullptr;  // per-iteration trace on stderr
    gather(scene, x);
    EnergyModel::Evaluation ev = energy_.evaluate(scene, g);

    while (true) {
        if (!ev.finite)
            throw ConvergenceError(step, std::numeric_limits<double>::quiet_NaN(),
                                   "energy or forces are not finite (check positions and parameters)");
        if (converged(ev)) break;
        if (stats.iterations >= params_.maxIterations)
            throw ConvergenceError(step, residualOf(ev),
                                   "no equilibrium after " + std::to_string(stats.iterations) +
                                       " Newton iterations (try a smaller punch increment)");

        Stopwatch assembly;
        energy_.assembleHessian(scene, params_.gaussNewton);
        if (linear_.analyzedPattern() != energy_.patternVersion())
            linear_.analyze(energy_.hessian(), energy_.patternVersion());
        stats.assemblySeconds += assembly.seconds();
        const double scale = meanPositiveDiagonal(energy_.hessian(), energy_.diagonal());
        if (!(scale > 0.0))
            throw ConvergenceError(step, residualOf(ev), "overlapping particles have no contact stiffness (bug)");

        // Find a shift whose step the energy accepts.
        bool accepted = false;
        double growth = 2.0;
        while (!accepted) {
            if (shift_ > 1e12)
                throw ConvergenceError(step, residualOf(ev),
                                       "every Newton step was rejected, even with a shift of 1e12 x the stiffness");
            Stopwatch factor;
            const bool factored = linear_.factorize(energy_.hessian(), energy_.diagonal(), shift_ * scale);
            stats.factorSeconds += factor.seconds();
            ++stats.linearIterations;
            if (!factored) {  // shifted Hessian not positive definite: raise the shift
                shift_ = std::max(shift_ * 10.0, 1e-8);
                continue;
            }
            Stopwatch solve;
            const bool solved = linear_.solve(-g, p);
            stats.solveSeconds += solve.seconds();
            if (linear_.kind() == LinearSolver::Kind::ConjugateGradient)
                stats.linearIterations += linear_.lastIterations() - 1;
            if (!solved) {
                shift_ = std::max(shift_ * 10.0, 1e-8);
                continue;
            }
            const double largest = largestParticleStep(p);
            if (largest > maxStep) p *= maxStep / largest;

            hp = energy_.hessian().selfadjointView<Eigen::Lower>() * p;
            const double slope = g.dot(p), curvature = p.dot(hp);
            const Eigen::VectorXd xOld = x;
            const long patternBefore = energy_.patternVersion();

            // Try the full step, then shorter ones along it: an energy evaluation costs far less than a
            // refactorization, and the usual failure (candidate pairs closing that the model did not see)
            // is cured by a shorter step.
            const int tries = params_.lineSearch ? 14 : 3;
            double alpha = 1.0;
            for (int attempt = 0; attempt < tries; ++attempt, alpha *= params_.lineSearch ? 0.5 : 0.25) {
                double predicted = -(alpha * slope + 0.5 * alpha * alpha * curvature);
                if (predicted <= 0.0) predicted = -alpha * slope;  // indefinite model: use its linear part
                x = xOld + alpha * p;
                scatter(x, scene);
                refresh();
                const EnergyModel::Evaluation trial = energy_.evaluate(scene, gTrial);
                const double actual = ev.energy - trial.energy;
                // Near equilibrium energy differences drown in round-off of the sum: judge by the residual.
                const double roundoff = 1e-12 * std::max(std::abs(ev.energy), std::abs(trial.energy));
                double ratio;
                if (std::abs(actual) <= roundoff && std::abs(predicted) <= roundoff)
                    ratio = trial.maxResidual < ev.maxResidual ? 1.0 : -1.0;
                else
                    ratio = predicted > 0.0 ? actual / predicted : -1.0;
                if (debug)
                    std::fprintf(stderr, "it %d res %.3e rel %.3e nF %d E %.6e dE %.3e pred %.3e ratio %.3f "
                                 "shift %.1e alpha %.3f step %.3e\n", stats.iterations, residualOf(ev),
                                 ev.maxRelativeOverlap, ev.forceContacts, ev.energy, actual, predicted, ratio,
                                 shift_, alpha, alpha * largest / meanRadius);
                // Line search: Armijo sufficient decrease along the Newton direction; otherwise the ratio test.
                const bool good = params_.lineSearch
                                      ? (std::abs(actual) <= roundoff ? ratio > 0.0 : actual >= -1e-4 * alpha * slope)
                                      : ratio > 1e-4;
                if (!trial.finite || !good) continue;
                accepted = true;
                if (params_.lineSearch) {
                    if (alpha == 1.0) shift_ = std::max(shift_ / 10.0, params_.minShift);
                } else if (alpha < 1.0) {
                    shift_ *= 2.0;  // the model over-reached: ask for shorter steps next time
                } else {
                    // Nielsen's update: lower the shift smoothly the better the model predicted.
                    const double t = 2.0 * std::min(ratio, 1.0) - 1.0;
                    shift_ = std::max(shift_ * std::max(1.0 / 3.0, 1.0 - t * t * t), params_.minShift);
                }
                ev = trial;
                g.swap(gTrial);
                break;
            }
            if (!accepted) {
                x = xOld;
                scatter(x, scene);
                refresh();
                shift_ = std::max(shift_ * growth, 1e-8);
                growth *= 2.0;
                if (energy_.patternVersion() != patternBefore) {
                    // A rebuild moved the Hessian to a new pattern: assemble it again at the old point.
                    energy_.assembleHessian(scene, params_.gaussNewton);
                    linear_.analyze(energy_.hessian(), energy_.patternVersion());
                }
            }
        }
        ++stats.iterations;
    }

    stats.converged = true;
    stats.jammed = ev.forceContacts > 0;
    stats.residual = residualOf(ev);
    stats.meanForce = ev.meanForce;
    stats.maxOverlapRatio = ev.maxOverlapRatio;
    evaluateContacts(scene);
    stats.seconds = total.seconds();
    scene.relaxation = stats;
}

}  // namespace compacta
