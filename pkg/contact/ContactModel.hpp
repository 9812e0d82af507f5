#pragma once
#include "core/Wall.hpp"
#include "pkg/contact/ContactLaws.hpp"
#include "pkg/contact/UnloadingLaw.hpp"

#include <string>

namespace compacta {

class Scene;

// The scene's contact law plus the wall conventions of SPEC 2. Stored in Scene::contactModel.
// The laws it can hold are ContactLaws.hpp's. A law with an elastic unloading keeps per-contact history when set:
// the largest overlap each contact reached, in Scene::contactHistory.
struct ContactModel {
    ContactLaw law;
    bool dieCurvature = false;  // use R_e = R sqrt(R_D / (R_D - R)) on the die wall instead of a flat

    PowerLaw pair(double ri, double rj) const;
    // Mirror convention: a sphere of radius R pressed by delta on a wall carries the force of two identical
    // spheres at gamma = 2 delta; the returned law takes gamma_w = 2 delta.
    PowerLaw wall(double radius, const Wall& wall) const;
    std::string lawName() const;

    // Whether the law keeps history (a plastic law with elastic unloading).
    bool hasHistory() const { return contactModulus() > 0.0; }
    // [Pa] E* of a sphere pair on the elastic unloading branch; 0 for a path-independent law.
    double contactModulus() const;
    // The law of one contact for its history gamma_max (0: never loaded), pair and wall (gamma_w = 2 delta).
    UnloadingLaw pairWithHistory(double ri, double rj, double gammaMax) const;
    UnloadingLaw wallWithHistory(double radius, const Wall& wall, double gammaMax) const;
    // The history a contact commits after a converged step at overlap gamma.
    static double updatedHistory(double history, double gamma) { return gamma > history ? gamma : history; }
};

// The scene's model, or an InputError saying none was set.
const ContactModel& contactModelOf(const Scene& scene);

// Sets the scene's contact model, with an empty history; a law with history also gets its commit
// (Scene::commitContactHistory, after every converged step).
void setContactModel(Scene& scene, ContactModel model);

}  // namespace compacta
