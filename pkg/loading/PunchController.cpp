#include "pkg/loading/PunchController.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/loading/DieMeasures.hpp"

#include <algorithm>
#include <cmath>

namespace compacta {

namespace {
Plane& planeOf(Scene& scene, int index) { return std::get<Plane>(scene.walls[index].shape); }

// Relative tolerance on hitting the density target, so the shortened last step counts as reaching it.
constexpr double kTargetSlack = 1e-12;
// Without a density target the punch stops here: past it the spheres' volume exceeds the die's.
constexpr double kDensityLimit = 1.0;
// The finest retry: 1/64 of the increment.
constexpr double kFinestRefinement = 1.0 / 64.0;
// A ramp factor that makes the fine increment exceed any nominal one, which increment() then takes.
constexpr double kNominalRamp = 1e6;
}  // namespace

PunchController::PunchController(Params p, std::string label) : Engine(std::move(label)), params_(p) {
    checkParameters(p, "PunchController");
    beforeSchedule_ = scheduled() && p.jammingFrom > 0.0;
}

bool PunchController::targetReached(Scene& scene) const {
    if (params_.targetDensity <= 0.0 && params_.targetPressure <= 0.0) return false;
    if (params_.targetPressure > 0.0) ensureContactsEvaluated(scene);
    const DieMeasures m = measureDie(scene);
    if (params_.targetDensity > 0.0 && m.density >= params_.targetDensity * (1.0 - kTargetSlack)) return true;
    return params_.targetPressure > 0.0 && m.sigmaUpper >= params_.targetPressure;
}

bool PunchController::refine() {
    // 1/64 of the increment is the finest retry: past that the failure is not the increment's fault. (A retry
    // that ends the schedule takes the nominal increment, whatever the refinement.)
    if (!params_.adaptive || (!retryEndsSchedule() && refinement_ <= kFinestRefinement)) return false;
    retry();
    stepBegun_ = true;
    return true;
}

void PunchController::retry() {
    // A fine step that fails at half its increment too is the jamming point in critical slowing down, which no
    // finer step resolves: on the 40k bed the 1e-3 step and its 5e-4 retry each failed their 1 000 000 L-BFGS
    // iterations, and one nominal step from the same state landed past the point, jammed, in 95 396
    // (studies/performance.md). So the schedule hands over to the nominal increment there, the uniform path's
    // jump. No default-schedule run on the 2 000, 6k and 20k beds failed twice in one step, so theirs is unchanged.
    if (retryEndsSchedule()) {
        scheduleDone_ = true;
        rampFactor_ = kNominalRamp;
        refinement_ = 1.0;
        scheduleCutAt_ = stepStartDensity_;
    } else {
        refinement_ = std::max(kFinestRefinement, 0.5 * refinement_);
    }
    ++failuresThisStep_;
}

void PunchController::beginStep(bool jammed, double density) {
    refinement_ = std::min(1.0, 2.0 * refinement_);  // the last step succeeded: grow back
    failuresThisStep_ = 0;
    stepStartDensity_ = density;
    if (scheduled()) advanceSchedule(jammed, density);
}

void PunchController::replay(double initialDensity, const std::vector<double>& density,
                             const std::vector<int>& jammed, const std::vector<int>& retries) {
    if (density.size() != jammed.size() || density.size() != retries.size())
        throw InputError("PunchController.replay: density, jammed and retries must have one entry per record");
    if (stepBegun_ || refinement_ != 1.0 || jammedSince_ >= 0.0 || scheduleDone_ || done_)
        throw InputError("PunchController.replay: the controller has already run; give the resumed scene a new one");
    // The first step starts from the unloaded bed, which no solve has called jammed.
    bool startJammed = false;
    double startDensity = initialDensity;
    for (std::size_t k = 0; k < density.size(); ++k) {
        if (retries[k] < 0) throw InputError("PunchController.replay: a step's retries must be >= 0");
        beginStep(startJammed, startDensity);
        for (int r = 0; r < retries[k]; ++r) retry();
        startJammed = jammed[k] != 0;
        startDensity = density[k];
    }
    beginStep(startJammed, startDensity);  // the next step's beginning: run() must not repeat it
    stepBegun_ = true;
}

void PunchController::advanceSchedule(bool jammed, double density) {
    if (!scheduled()) return;
    if (beforeSchedule_) beforeSchedule_ = density < params_.jammingFrom;
    if (beforeSchedule_) return;  // a bed jammed below jammingFrom starts its span there
    if (scheduleCutAt_ > 0.0) return;  // a retry cut the schedule: nominal increments to the end
    if (scheduleDone_ && (jammed || !params_.jammingRestart)) {
        rampFactor_ = std::min(params_.jammingRamp * rampFactor_, kNominalRamp);
        return;
    }
    if (!jammed) {  // at or below the jamming point again: fine increments, and the span starts anew
        jammedSince_ = -1.0;
        scheduleDone_ = false;
        rampFactor_ = 1.0;
        return;
    }
    if (jammedSince_ < 0.0) jammedSince_ = density;
    if (density >= jammedSince_ + params_.jammingSpan) {
        scheduleDone_ = true;
        rampFactor_ = params_.jammingRamp;  // this step already takes the grown increment
    }
}

double PunchController::increment(const Scene& scene, double gap) const {
    const double nominal = params_.step > 0.0 ? params_.step : params_.strainIncrement * gap;
    double dh = nominal;
    if (scheduled() && !beforeSchedule_)
        dh = std::min(nominal, rampFactor_ * params_.jammingIncrement * gap);
    dh *= refinement_;
    if (params_.targetDensity > 0.0) {
        const DieWalls w = DieWalls::find(scene);
        const double dieRadius = std::get<Cylinder>(scene.walls[w.die].shape).radius;
        const double gapAtTarget = solidVolume(scene) / (M_PI * dieRadius * dieRadius * params_.targetDensity);
        if (gap - dh < gapAtTarget) dh = gap - gapAtTarget;
    }
    return dh;
}

void PunchController::run(Scene& scene) {
    const DieWalls w = DieWalls::find(scene);
    if (!w.hasPunches())
        throw InputError("PunchController: the scene has no 'lower_punch' and 'upper_punch' planes");
    if (params_.targetDensity > 0.0 && w.die < 0)
        throw InputError("PunchController: a density target needs a die wall (a cylinder named 'die')");
    if (scheduled() && w.die < 0)
        throw InputError("PunchController: a jamming schedule needs a die wall (a cylinder named 'die')");
    if (!stepBegun_)
        beginStep(scene.relaxation.jammed, scheduled() ? measureDie(scene).density : 0.0);
    stepBegun_ = false;
    if (targetReached(scene)) {
        done_ = true;
        scene.requestStop();
        return;
    }
    if (params_.targetDensity <= 0.0 && w.die >= 0 && measureDie(scene).density >= kDensityLimit)
        throw InputError("PunchController: the density reached 1 (the spheres' volume fills the die) without a "
                         "density target; give until=compacta.density(x) with x < 1");
    Plane& lower = planeOf(scene, w.lowerPunch);
    Plane& upper = planeOf(scene, w.upperPunch);
    const double gap = upper.point.z() - lower.point.z();
    const double dh = increment(scene, gap);
    if (!(dh < gap)) throw InputError("PunchController: the increment would close the die completely");
    // An axial contact gains gamma/(2R) of about the log strain dh/gap from this step's move: overlaps far
    // below that are below what the step resolves (the onset is resolved to one increment).
    scene.contactResolution = params_.unjammedFraction * std::log(gap / (gap - dh));

    const double lowerOld = lower.point.z();
    if (params_.doubleEnded) {
        lower.point.z() += 0.5 * dh;
        upper.point.z() -= 0.5 * dh;
    } else {
        upper.point.z() -= dh;
    }
    if (params_.affinePredictor) {
        const double ratio = (gap - dh) / gap;
        for (Sphere& s : scene.spheres) s.position.z() = lower.point.z() + (s.position.z() - lowerOld) * ratio;
    }
    done_ = false;
}

}  // namespace compacta
