#include "pkg/loading/IsotropicCompression.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/loading/DieMeasures.hpp"
#include "pkg/loading/PeriodicMeasures.hpp"

#include <cmath>

namespace compacta {

namespace {
// Relative slack on the packing-fraction target, so the shortened last step counts as reaching it.
constexpr double kTargetSlack = 1e-12;
}  // namespace

IsotropicCompression::IsotropicCompression(Params p, std::string label) : Engine(std::move(label)), params_(p) {
    checkParameters(p, "IsotropicCompression");
    if (p.strain == 0.0) throw InputError("IsotropicCompression: strain must be non-zero (> 0 compresses)");
}

bool IsotropicCompression::targetReached(Scene& scene) const {
    if (!scene.cell) throw InputError("IsotropicCompression: the scene has no periodic cell");
    if (params_.targetPackingFraction <= 0.0 && params_.targetPressure <= 0.0) return false;
    const bool compressing = params_.strain > 0.0;
    const double phi = solidVolume(scene) / scene.cell->volume();
    const double target = params_.targetPackingFraction;
    if (target > 0.0 && (compressing ? phi >= target * (1.0 - kTargetSlack) : phi <= target * (1.0 + kTargetSlack)))
        return true;
    if (params_.targetPressure <= 0.0) return false;
    ensureContactsEvaluated(scene);
    const double p = measurePeriodic(scene).pressure;
    return compressing ? p >= params_.targetPressure : p <= params_.targetPressure;
}

void IsotropicCompression::run(Scene& scene) {
    if (targetReached(scene)) {
        done_ = true;
        scene.requestStop();
        return;
    }
    double factor = 1.0 - params_.strain;
    const double target = params_.targetPackingFraction;
    if (target > 0.0) {  // phi scales as factor^-3: do not step past the target
        const double phi = solidVolume(scene) / scene.cell->volume();
        const double toTarget = std::cbrt(phi / target);
        if (params_.strain > 0.0 ? factor < toTarget : factor > toTarget) factor = toTarget;
    }
    scene.cell->lengths *= factor;
    for (Sphere& s : scene.spheres) s.position *= factor;
    done_ = false;
}

}  // namespace compacta
