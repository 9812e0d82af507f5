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
    virtual void run(Scene& scene) = 0;
    virtual const char* typeName() const = 0;

    std::string label;  // finds the engine from a script: scene["punch"]
    Trigger when;
};

}  // namespace compacta
