#pragma once
#include "core/Engine.hpp"

namespace compacta {

// Keeps Scene::candidates and Scene::wallCandidates complete for the current positions. A solver that
// moves particles calls refresh() after each move; it rebuilds only when the candidate lists may have
// gone stale.
class Collider : public Engine {
public:
    using Engine::Engine;
    void run(Scene& scene) override { refresh(scene); }
    // Returns true when the candidate lists were rebuilt (their sizes or members may have changed).
    virtual bool refresh(Scene& scene) = 0;
};

}  // namespace compacta
