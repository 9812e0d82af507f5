#include "core/Scene.hpp"

#include "core/Errors.hpp"

namespace compacta {

bool Scene::advance() {
    stopRequested_ = false;
    for (const auto& e : engines) {
        if (!e->when(step_)) continue;
        e->run(*this);
        // A stop request ends the pass before the step counts: nothing after it sees a half-made step.
        if (stopRequested_) return false;
    }
    ++step_;
    return true;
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
