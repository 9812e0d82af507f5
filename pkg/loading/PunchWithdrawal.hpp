#pragma once
#include "core/Engine.hpp"
#include "core/Parameters.hpp"

namespace compacta {

class Scene;

// Raises the upper punch by one increment per step, after a compaction, and stops the run once the upper
// punch carries no force: the bed's springback. Each step maps the particles' axial coordinates affinely with
// the punch gap (the predictor of SPEC 3, here an expansion) before the solve. A step that fails to converge
// is retried with half the increment, as PunchController does.
class PunchWithdrawal final : public Engine {
public:
    struct Params {
        double step = 0.0;            // [m] upward punch displacement per step (the gap grows by this much)
        bool affinePredictor = true;  // map axial coordinates with the gap before the solve
        bool adaptive = true;         // retry a step that failed to converge with half the increment

        // The one declaration of these fields (core/Parameters.hpp).
        template <class Visitor>
        static void declare(Visitor& v) {
            v(&Params::step, "step", Range::above(0.0), "[m] upward punch displacement per step");
            v(&Params::affinePredictor, "affine_predictor", "map axial coordinates with the gap before the solve");
            v(&Params::adaptive, "adaptive", "retry a step that failed to converge with half the increment");
        }
    };
    explicit PunchWithdrawal(Params p, std::string label = "");
    void run(Scene& scene) override;
    const char* typeName() const override { return "PunchWithdrawal"; }
    // True once the upper punch carries no force (the run stopped there).
    bool done() const { return done_; }
    bool canRefine() const override { return params_.adaptive; }
    bool refine() override;
    double refinement() const { return refinement_; }
    const Params& params() const { return params_; }
    // [N] total force the particles exert on the upper punch in the scene's current state.
    static double upperPunchForce(Scene& scene);

private:
    Params params_;
    bool done_ = false;
    double refinement_ = 1.0;  // fraction of the nominal increment in use
    bool retrying_ = false;
};

}  // namespace compacta
