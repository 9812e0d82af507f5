#pragma once
#include "core/Engine.hpp"
#include "core/Parameters.hpp"

#include <vector>

namespace compacta {

class Scene;

// Moves the upper punch (or both punches) towards the other by one increment per step, maps every
// particle's axial coordinate affinely with the punch gap (the predictor of SPEC 3), and stops the run once
// the target density or punch pressure is reached. The last increment is shortened so the density target
// is hit exactly.
//
// Jamming schedule (jammingIncrement > 0, and no fixed step): from the first step (or from the first state at or past the density
// jammingFrom) until the bed has stayed jammed over a density span of jammingSpan, every increment is
// jammingIncrement x H; then the increment grows by jammingRamp each step back to the nominal one,
// so the states past the onset are spaced evenly in log(rho - rho_c), as the power laws of the fits are, and a
// state that is unjammed again takes the fine increment once more (until a retry cut the schedule). The jamming
// transition is where the path depends on the increment: at 4e-3 per step the bed jams ~0.009 lower in density
// than at 1e-3, and at 1.6e-2 the curve has one state per 0.01 of density there, too few for theta; past it
// sigma(rho), Z(rho) and the structure do not depend on the increment within the seed noise
// (studies/physics_validation.md). "Jammed" is the relaxation's verdict on the previous step
// (Scene::relaxation.jammed: some contact carries force); an unjammed state restarts the span. A fine step that
// fails at its increment and again at half of it ends the schedule: it is retried at the nominal increment, which
// jumps over a jamming point the fine steps cannot resolve (scheduleCutAt()).
class PunchController final : public Engine {
public:
    // The defaults are the reference path's, so a scene script that builds the punch with no keyword takes
    // the same path as `compacta compact` (studies/physics_validation.md, studies/accuracy.md).
    struct Params {
        double step = 0.0;              // [m] fixed punch displacement per step (0: by strainIncrement)
        double strainIncrement = 1.6e-2;  // the gap shrinks by strainIncrement x H each step (the nominal one)
        bool doubleEnded = false;       // move both punches, each by half the increment
        double targetDensity = 0.0;     // stop at this relative density (0: none)
        double targetPressure = 0.0;    // [Pa] stop when the upper punch pressure reaches this (0: none)
        bool affinePredictor = true;    // map axial coordinates with the gap before the solve
        bool adaptive = true;           // retry a step that failed to converge with half the increment
        double jammingIncrement = 1e-3;  // fraction of the gap per step until the bed has stayed jammed over
                                         // jammingSpan (0: no schedule, every step is the nominal increment)
        double jammingSpan = 0.0;       // density span past the jamming onset kept at jammingIncrement
        double jammingRamp = 1.2589254117941673;  // then the increment grows by this per jammed step, up to the
                                        // nominal one: 10^(1/10), ten states per decade of rho - rho_c
        bool jammingRestart = true;     // an unjammed state past the span takes the fine increment again
        double jammingFrom = 0.0;       // below this density the schedule takes the nominal increment
        double unjammedFraction = 0.05;  // a step's state is unjammed when no overlap gamma/(2R) exceeds this
                                         // fraction of its log-strain increment (Scene::contactResolution);
                                         // 0: the solvers' own force threshold (doc/physics.md)

        // The one declaration of these fields (core/Parameters.hpp).
        template <class Visitor>
        static void declare(Visitor& v) {
            v(&Params::step, "step", Range::atLeast(0.0),
              "[m] fixed punch displacement per step; > 0 replaces strain_increment and the jamming schedule");
            v(&Params::strainIncrement, "strain_increment", Range::open(0.0, 0.5),
              "nominal increment: the punch gap shrinks by this fraction of itself each step");
            v(&Params::doubleEnded, "double_ended", "move both punches, each by half the increment");
            v(&Params::targetDensity, "target_density", Range::closedOpen(0.0, 2.0),
              "stop at this relative density (0: none)");
            v(&Params::targetPressure, "target_pressure", Range::atLeast(0.0),
              "[Pa] stop when the upper punch pressure reaches this (0: none)");
            v(&Params::affinePredictor, "affine_predictor", "map axial coordinates with the gap before the solve");
            v(&Params::adaptive, "adaptive", "retry a step that failed to converge with half the increment");
            v(&Params::jammingIncrement, "jamming_increment", Range::closedOpen(0.0, 0.5),
              "the jamming schedule's fine increment, a fraction of the gap, until the bed has stayed jammed over "
              "jamming_span (0: no schedule)");
            v(&Params::jammingSpan, "jamming_span", Range::closed(0.0, 1.0),
              "density span past the jamming onset kept at jamming_increment");
            v(&Params::jammingRamp, "jamming_ramp", Range::closed(1.0, 16.0),
              "past the span the increment grows by this per jammed step, up to strain_increment");
            v(&Params::jammingRestart, "jamming_restart",
              "an unjammed state past the span takes the fine increment again");
            v(&Params::jammingFrom, "jamming_from", Range::closedOpen(0.0, 2.0),
              "below this density the schedule takes the nominal increment (0: the schedule starts at once)");
            v(&Params::unjammedFraction, "unjammed_fraction", Range::closed(0.0, 0.5),
              "a state is unjammed when no overlap gamma/(2R) exceeds this fraction of its step's strain (0: the "
              "solvers' force threshold)");
        }
    };
    explicit PunchController(Params p, std::string label = "");
    void run(Scene& scene) override;
    const char* typeName() const override { return "PunchController"; }
    bool done() const { return done_; }
    bool canRefine() const override { return params_.adaptive; }
    // Halves the increment of the step being retried (the schedule's second failure in one step: the nominal
    // increment instead, and the schedule ends); the increment grows back (x2 per step) afterwards.
    bool refine() override;
    double refinement() const { return refinement_; }
    // The density of the state from which the schedule's fine steps gave way to the nominal increment (0: never).
    double scheduleCutAt() const { return scheduleCutAt_; }
    // Whether the next increment is still the schedule's fine one (always false without a schedule).
    bool inJammingSchedule() const { return scheduled() && !scheduleDone_ && !beforeSchedule_; }
    const Params& params() const { return params_; }
    // Whether the scene's current state meets a target.
    bool targetReached(Scene& scene) const;
    // Puts the controller where it was after the recorded steps of a run, so that a resumed run (from the last
    // record, py/compacta/resume.py) takes the increments the uninterrupted run would have taken. Record k is
    // the state after step k: its density, whether its solve was jammed, and how often the step was retried.
    // initialDensity is the density the run started from. The controller replays the beginning of every
    // step, the next one's included, so it must be new (no step run yet).
    void replay(double initialDensity, const std::vector<double>& density, const std::vector<int>& jammed,
                const std::vector<int>& retries);

private:
    // Whether the steps follow the jamming schedule: a fixed step in metres takes none.
    bool scheduled() const { return params_.step <= 0.0 && params_.jammingIncrement > 0.0; }
    double increment(const Scene& scene, double gap) const;
    // What a new step (not a retry) starts with: the increment grows back after a success, and the schedule
    // follows the bed through jamming. jammed and density describe the state the step starts from.
    void beginStep(bool jammed, double density);
    void advanceSchedule(bool jammed, double density);
    // What a failed step is retried with (refine(), and replay() of the recorded retries).
    void retry();
    // Whether the next retry is a fine step's second one, which takes the nominal increment and ends the schedule.
    bool retryEndsSchedule() const { return inJammingSchedule() && failuresThisStep_ == 1; }
    Params params_;
    bool done_ = false;
    double refinement_ = 1.0;  // fraction of the nominal increment in use
    bool stepBegun_ = false;   // the next run() continues a step whose beginStep ran (a retry, or a replay)
    double jammedSince_ = -1.0;  // density at which the bed last became jammed (-1: unjammed)
    bool scheduleDone_ = false;  // the span is past: increments ramp back to the nominal one
    bool beforeSchedule_ = false;  // the density is still below jammingFrom: nominal increments
    double rampFactor_ = 1.0;    // multiplies the fine increment; grows by jammingRamp per step past the span
    int failuresThisStep_ = 0;   // retries of the step being run so far
    double stepStartDensity_ = 0.0;  // the density the step being run started from
    double scheduleCutAt_ = 0.0;     // see scheduleCutAt()
};

}  // namespace compacta
