#pragma once

namespace compacta {

class Scene;

// Indexes of the die's walls in Scene::walls, found by name ("lower_punch", "upper_punch", "die").
struct DieWalls {
    int lowerPunch = -1;
    int upperPunch = -1;
    int die = -1;
    static DieWalls find(const Scene& scene);
    bool hasPunches() const { return lowerPunch >= 0 && upperPunch >= 0; }
};

// Relative density, punch pressures and die-wall reaction of SPEC 4, from the scene's current contact
// lists (the caller makes sure they describe the current positions).
struct DieMeasures {
    double density = 0.0;          // N (4/3) pi R^3 / (pi R_D^2 H)
    double solidFraction = 0.0;    // density less the lens volume of pair contacts
    double punchGap = 0.0;         // [m] H
    double upperZ = 0.0;           // [m]
    double lowerZ = 0.0;           // [m]
    double sigmaUpper = 0.0;       // [Pa]
    double sigmaLower = 0.0;       // [Pa]
    double dieRadialForce = 0.0;   // [N]
    double diePressure = 0.0;      // [Pa] radial force / (pi D H)
};

// Throws InputError if the scene has no punches; density and pressures stay 0 without a die.
DieMeasures measureDie(const Scene& scene);
// N (4/3) pi R^3 of the bed: the solid volume the density counts.
double solidVolume(const Scene& scene);

}  // namespace compacta
