#pragma once
#include <Eigen/Core>
#include <string>
#include <variant>

namespace compacta {

// A rigid frictionless plane; particles live on the side the unit normal points to.
struct Plane {
    Eigen::Vector3d point = Eigen::Vector3d::Zero();   // [m] any point of the plane
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); // unit, into the domain
};

// A rigid frictionless cylinder parallel to z; particles live inside it (the die).
struct Cylinder {
    Eigen::Vector2d axis = Eigen::Vector2d::Zero();  // [m] (x, y) of the axis
    double radius = 0.0;                             // [m]
};

struct Wall {
    std::string name;  // "lower_punch", "upper_punch", "die", ...
    std::variant<Plane, Cylinder> shape;
};

// Where a sphere centre stands relative to a wall: gap h from the wall surface (positive inside the
// domain) and the unit normal of the wall at the closest point, pointing into the domain. The wall
// deformation of a sphere of radius R is delta = R - h.
struct WallGap {
    double gap = 0.0;                                  // [m]
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double curvature = 0.0;                            // [1/m] 1/r_perp for the die, 0 for a plane
};

WallGap wallGap(const Wall& wall, const Eigen::Vector3d& centre);

}  // namespace compacta
