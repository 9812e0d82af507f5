#include "pkg/loading/PunchWithdrawal.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/loading/DieMeasures.hpp"

#include <algorithm>
#include <cmath>

namespace compacta {

PunchWithdrawal::PunchWithdrawal(Params p, std::string label) : Engine(std::move(label)), params_(p) {
    checkParameters(p, "PunchWithdrawal");
}

double PunchWithdrawal::upperPunchForce(Scene& scene) {
    const DieWalls w = DieWalls::find(scene);
    if (!w.hasPunches()) throw InputError("PunchWithdrawal: the scene has no 'lower_punch' and 'upper_punch' planes");
    ensureContactsEvaluated(scene);
    double force = 0.0;
    for (const WallContact& c : scene.wallContacts)
        if (c.wall == w.upperPunch) force += c.force;
    return force;
}

bool PunchWithdrawal::refine() {
    // 1/64 of the increment is the finest retry, as for PunchController.
    if (!params_.adaptive || refinement_ <= 1.0 / 64.0) return false;
    refinement_ *= 0.5;
    retrying_ = true;
    return true;
}

void PunchWithdrawal::run(Scene& scene) {
    if (!retrying_) refinement_ = std::min(1.0, 2.0 * refinement_);  // the last step succeeded: grow back
    retrying_ = false;
    if (!(upperPunchForce(scene) > 0.0)) {
        done_ = true;
        scene.requestStop();
        return;
    }
    const DieWalls w = DieWalls::find(scene);
    Plane& lower = std::get<Plane>(scene.walls[w.lowerPunch].shape);
    Plane& upper = std::get<Plane>(scene.walls[w.upperPunch].shape);
    const double gap = upper.point.z() - lower.point.z();
    const double dh = refinement_ * params_.step;
    upper.point.z() += dh;
    if (params_.affinePredictor) {
        const double ratio = (gap + dh) / gap;
        for (Sphere& s : scene.spheres) s.position.z() = lower.point.z() + (s.position.z() - lower.point.z()) * ratio;
    }
    done_ = false;
}

}  // namespace compacta
