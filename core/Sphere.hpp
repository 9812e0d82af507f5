#pragma once
#include <Eigen/Core>

namespace compacta {

// A frictionless, weightless spherical particle. Rotations carry no energy, so only the centre moves.
struct Sphere {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m]
    double radius = 0.0;                                 // [m]
};

}  // namespace compacta
