#pragma once
#include <Eigen/Core>

#include <cmath>

namespace compacta {

// An orthorhombic triply periodic cell [0, Lx) x [0, Ly) x [0, Lz): space tiles with copies of it, so a
// bed in it has no walls. A pair interacts through one lattice image, the one the collider chose
// (Scene::candidateImages).
struct PeriodicCell {
    Eigen::Vector3d lengths = Eigen::Vector3d::Ones();  // [m]

    double volume() const { return lengths.prod(); }
    // The lattice translation n .* L of an integer image n (stored as doubles).
    Eigen::Vector3d translation(const Eigen::Vector3d& image) const { return image.cwiseProduct(lengths); }
    // The copy of p inside the cell.
    Eigen::Vector3d wrap(const Eigen::Vector3d& p) const {
        Eigen::Vector3d q;
        for (int d = 0; d < 3; ++d) {
            q[d] = p[d] - lengths[d] * std::floor(p[d] / lengths[d]);
            if (q[d] >= lengths[d]) q[d] = 0.0;  // p just below 0: the subtraction rounds up to L
        }
        return q;
    }
};

}  // namespace compacta
