#pragma once
#include "core/ContactHistory.hpp"
#include "core/Engine.hpp"
#include "core/Interaction.hpp"
#include "core/PeriodicCell.hpp"
#include "core/RelaxationStats.hpp"
#include "core/Sphere.hpp"
#include "core/Wall.hpp"

#include <any>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace compacta {

// Everything a simulation is: bodies, walls, the interaction lists the engines maintain, and the engine
// list that advances it. No global state: two scenes never share anything.
class Scene {
public:
    std::vector<Sphere> spheres;
    std::vector<Wall> walls;
    std::vector<std::shared_ptr<Engine>> engines;
    // Set for a triply periodic scene (no walls); unset, every code path is the die's.
    std::optional<PeriodicCell> cell;

    // Maintained by the collider.
    std::vector<CandidatePair> candidates;
    // Periodic scenes only (empty otherwise): per candidate, the integer image n of j, so the pair's
    // separation is x_j - x_i + n .* L.
    std::vector<Eigen::Vector3d> candidateImages;
    std::vector<WallCandidate> wallCandidates;
    long colliderBuilds = 0;  // bumped on every rebuild so dependants know when lists changed

    // Maintained by whoever evaluates the contact law (the relaxation, or the recorder on demand).
    std::vector<PairContact> pairContacts;
    std::vector<WallContact> wallContacts;
    long contactsStep = -1;  // the step whose positions the contact lists describe; -1: never evaluated

    RelaxationStats relaxation;
    // gamma/(2R) up to which the current step's contacts count as touching without load: 0 at the start of
    // every pass of the engine list, then set by a loading engine from its increment
    // (PunchController::Params::unjammedFraction). A state with no loaded overlap above the larger of it and
    // the solver's force threshold is unjammed (EnergyModel::Evaluation::unjammed).
    double contactResolution = 0.0;
    int stepRetries = 0;      // times the last step was retried with a refined engine (smaller increment)
    int maxStepRetries = 6;   // then the ConvergenceError reaches the caller

    // The contact law. Core does not know law types: pkg/contact stores a ContactModel here.
    std::any contactModel;
    // A law with memory keeps its per-contact state here; advance() calls commitContactHistory (set by
    // pkg/contact's setContactModel for such a law) once a step has converged, and at no other time.
    ContactHistory contactHistory;
    std::function<void(Scene&)> commitContactHistory;

    // Polled by the solvers between iterations (pollInterrupt), so that Ctrl-C reaches a run whose single step
    // lasts minutes. The Python binding sets it, for calls from the interpreter's main thread, to run the
    // interpreter's signal handlers; a handler that raises makes it throw. The step it stops is left
    // unfinished, so the scene refuses to advance again (its recorder keeps every completed step).
    std::function<void()> interruptPoll;
    // Calls interruptPoll at most every 50 ms of wall time; rethrows what it throws.
    void pollInterrupt();
    bool interrupted() const { return interrupted_; }

    long step() const { return step_; }
    // A resumed run (py/compacta/resume.py) continues a recording's step numbering: the scene starts at
    // `step` instead of 0. Only before the scene's first step.
    void resumeAt(long step);
    // Runs `steps` passes of the engine list; stops early if an engine requests it.
    void run(long steps);
    // Runs steps until the predicate holds (checked before each step), an engine requests a stop, or
    // maxSteps passes have run. Returns the number of steps run.
    long runUntil(const std::function<bool(const Scene&)>& predicate, long maxSteps);
    // One pass of the engine list. Returns false when an engine asked the run to stop.
    bool advance();
    // An engine calls this when the scene has nothing more to do (e.g. the punch reached its target).
    void requestStop() { stopRequested_ = true; }
    bool stopRequested() const { return stopRequested_; }

    Engine* engine(const std::string& label) const;
    template <class E> E* findEngine() const {
        for (const auto& e : engines)
            if (auto* typed = dynamic_cast<E*>(e.get())) return typed;
        return nullptr;
    }

private:
    void runEngines();
    long step_ = 0;
    bool stopRequested_ = false;
    bool interrupted_ = false;
    std::chrono::steady_clock::time_point lastPoll_{};
};

}  // namespace compacta
