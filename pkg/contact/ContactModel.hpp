#pragma once
#include "core/Wall.hpp"
#include "pkg/contact/HertzElastic.hpp"
#include "pkg/contact/StorakersPlastic.hpp"

#include <string>
#include <variant>

namespace compacta {

class Scene;

using ContactLaw = std::variant<HertzElastic, StorakersPlastic>;

// The scene's contact law plus the wall conventions of SPEC 2. Stored in Scene::contactModel.
struct ContactModel {
    ContactLaw law;
    bool dieCurvature = false;  // use R_e = R sqrt(R_D / (R_D - R)) on the die wall instead of a flat

    PowerLaw pair(double ri, double rj) const;
    // Mirror convention: a sphere of radius R pressed by delta on a wall carries the force of two identical
    // spheres at gamma = 2 delta; the returned law takes gamma_w = 2 delta.
    PowerLaw wall(double radius, const Wall& wall) const;
    std::string lawName() const;
};

// The scene's model, or an InputError saying none was set.
const ContactModel& contactModelOf(const Scene& scene);

}  // namespace compacta
