#include "pkg/contact/ContactModel.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"

#include <cmath>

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

std::string ContactModel::lawName() const {
    return std::visit([](const auto& l) { return std::string(l.name); }, law);
}

const ContactModel& contactModelOf(const Scene& scene) {
    const auto* model = std::any_cast<ContactModel>(&scene.contactModel);
    if (!model) throw InputError("the scene has no contact law: give one, e.g. Scene.die(bed, law=HertzElastic(...))");
    return *model;
}

}  // namespace compacta
