#include "core/Scene.hpp"

#include "core/Errors.hpp"

namespace compacta {

void Scene::runEngines() {
    contactResolution = 0.0;  // a loading engine sets its step's; a pass without one uses the solvers' own
    for (const auto& e : engines) {
        if (!e->when(step_)) continue;
        e->run(*this);
        // A stop request ends the pass before the step counts: nothing after it sees a half-made step.
        if (stopRequested_) return;
    }
}

bool Scene::advance() {
    if (interrupted_)
        throw InputError("Scene: an interrupt stopped step " + std::to_string(step_) +
                         " before it finished, so the scene is not at an equilibrium any more; build it again "
                         "(or continue its recording with `compacta resume`)");
    for (const auto& e : engines) {
        if (e->owner && e->owner != this)
            throw InputError(std::string("Scene: the engine ") + e->typeName() +
                             (e->label.empty() ? "" : " '" + e->label + "'") +
                             " already ran in another scene; give each scene new engines");
        e->owner = this;
    }
    for (const auto& e : engines) e->prepare(*this);
    stopRequested_ = false;
    stepRetries = 0;
    bool refinable = false;
    for (const auto& e : engines) refinable = refinable || e->canRefine();
    if (!refinable) {
        runEngines();
    } else {
        // Keep what a retry needs to start the step again: positions and walls (the rest is rebuilt).
        const std::vector<Sphere> spheresBefore = spheres;
        const std::vector<Wall> wallsBefore = walls;
        while (true) {
            try {
                runEngines();
                break;
            } catch (const ConvergenceError& failure) {
                bool refined = false;
                if (stepRetries < maxStepRetries)
                    for (const auto& e : engines) refined = e->refine() || refined;
                if (!refined) {
                    if (stepRetries == 0) throw;
                    throw ConvergenceError(failure.step(), failure.residual(),
                                           failure.why() + "; also after " + std::to_string(stepRetries) +
                                               " retries with a refined punch increment");
                }
                ++stepRetries;
                spheres = spheresBefore;
                walls = wallsBefore;
                contactsStep = -1;
                stopRequested_ = false;
            }
        }
    }
    // Every engine of the step ran without a ConvergenceError: the state it reached is the one to remember.
    if (commitContactHistory) commitContactHistory(*this);
    if (stopRequested_) return false;
    ++step_;
    return true;
}

void Scene::pollInterrupt() {
    if (!interruptPoll) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - lastPoll_ < std::chrono::milliseconds(50)) return;
    lastPoll_ = now;
    try {
        interruptPoll();
    } catch (...) {
        interrupted_ = true;
        throw;
    }
}

void Scene::resumeAt(long step) {
    if (step < 0) throw InputError("Scene.resume_at: the step must be >= 0, got " + std::to_string(step));
    if (step_ != 0) throw InputError("Scene.resume_at: the scene has already run " + std::to_string(step_) + " steps");
    step_ = step;
}

void Scene::run(long steps) {
    if (steps < 0) throw InputError("Scene.run: steps must be >= 0, got " + std::to_string(steps));
    for (long k = 0; k < steps; ++k)
        if (!advance()) return;
}

long Scene::runUntil(const std::function<bool(const Scene&)>& predicate, long maxSteps) {
    if (maxSteps < 0) throw InputError("Scene.run_until: max_steps must be >= 0");
    long done = 0;
    while (done < maxSteps && !predicate(*this)) {
        if (!advance()) break;
        ++done;
    }
    return done;
}

Engine* Scene::engine(const std::string& label) const {
    for (const auto& e : engines)
        if (e->label == label) return e.get();
    return nullptr;
}

}  // namespace compacta
