#pragma once
#include "core/Trigger.hpp"

#include <string>

namespace compacta {

class Scene;

// One stage of a step. The Scene runs its engine list in order; an engine that is not in the list
// costs nothing.
class Engine {
public:
    explicit Engine(std::string label = "", Trigger when = Trigger::always())
        : label(std::move(label)), when(when) {}
    virtual ~Engine() = default;
    // Called before every pass of the engine list, before any engine runs: an engine that must exist before the
    // first step (the recorder's file, with zero records) sets itself up here. The default does nothing.
    virtual void prepare(Scene& /*scene*/) {}
    virtual void run(Scene& scene) = 0;
    virtual const char* typeName() const = 0;
    // Whether refine() can ever make a step easier; the Scene snapshots the state only if some engine can.
    virtual bool canRefine() const { return false; }
    // A later engine of this step failed to converge: make the retried step easier (the punch takes a
    // smaller increment) and return true, or return false if there is nothing left to refine.
    virtual bool refine() { return false; }

    std::string label;  // finds the engine from a script: scene["punch"]
    Trigger when;
    // The scene this engine first ran in: engines keep state (a finished punch, an open file), so one engine
    // in two scenes would silently carry it over. Scene::advance refuses that.
    const Scene* owner = nullptr;
};

}  // namespace compacta
