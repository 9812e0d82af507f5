#include "pkg/contact/ContactModel.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"

#include "pkg/contact/ContactEvaluation.hpp"

#include <cmath>
#include <utility>

namespace compacta {

PowerLaw ContactModel::pair(double ri, double rj) const {
    return std::visit([&](const auto& l) { return l.pair(ri, rj); }, law);
}

PowerLaw ContactModel::wall(double radius, const Wall& w) const {
    double r = radius;
    if (dieCurvature) {
        if (const auto* die = std::get_if<Cylinder>(&w.shape)) {
            if (die->radius <= radius) throw InputError("die radius must exceed the particle radius");
            r = radius * std::sqrt(die->radius / (die->radius - radius));
        }
    }
    return pair(r, r);
}

std::string ContactModel::lawName() const { return compacta::lawName(law); }

double ContactModel::contactModulus() const {
    const auto unloading = unloadingOf(law);
    return unloading ? unloading->pairModulus() : 0.0;
}

UnloadingLaw ContactModel::pairWithHistory(double ri, double rj, double gammaMax) const {
    return UnloadingLaw(pair(ri, rj), contactModulus(), gammaMax);
}

UnloadingLaw ContactModel::wallWithHistory(double radius, const Wall& w, double gammaMax) const {
    return UnloadingLaw(wall(radius, w), contactModulus(), gammaMax);
}

void setContactModel(Scene& scene, ContactModel model) {
    const bool history = model.hasHistory();
    scene.contactModel = std::move(model);
    scene.contactHistory.clear();
    scene.contactsStep = -1;
    scene.commitContactHistory = history ? std::function<void(Scene&)>(commitContactHistory) : nullptr;
}

const ContactModel& contactModelOf(const Scene& scene) {
    const auto* model = std::any_cast<ContactModel>(&scene.contactModel);
    if (!model) throw InputError("the scene has no contact law: give one, e.g. Scene.die(bed, law=HertzElastic(...))");
    return *model;
}

}  // namespace compacta
