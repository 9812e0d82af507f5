#pragma once
#include <Eigen/Core>

namespace compacta {

class Scene;

// Packing fraction, virial stress and elastic energy of a periodic cell (SPEC 3 energy), from the scene's
// current pair-contact list (the caller makes sure it describes the current positions).
struct PeriodicMeasures {
    double packingFraction = 0.0;  // sum (4/3) pi R^3 / V
    double volume = 0.0;           // [m^3] V = Lx Ly Lz
    Eigen::Matrix3d stress = Eigen::Matrix3d::Zero();  // [Pa] (1/V) sum F d n n^T, compression positive
    double pressure = 0.0;         // [Pa] trace / 3 = (1/3V) sum F d over pair contacts
    double energy = 0.0;           // [J] sum W(gamma) over pair contacts
    int contacts = 0;              // pair contacts with positive overlap
};

// Throws InputError if the scene has no periodic cell.
PeriodicMeasures measurePeriodic(const Scene& scene);

}  // namespace compacta
