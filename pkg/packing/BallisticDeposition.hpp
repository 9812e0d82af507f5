#pragma once
#include "pkg/packing/SupportCone.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace compacta {

// Drop-and-roll deposition of monodisperse spheres in a cylindrical die (SPEC 6): die axis x = y = 0,
// floor z = 0, gravity -z. Each sphere falls from a uniformly random (x, y), rolls without friction by
// steepest descent over one support, then in the groove of two, and stops where three supports (spheres,
// floor, die wall) hold it stably, or on touching the floor. Geometric, no dynamics. The same Params
// give the same bed bit for bit with the same build.
class BallisticDeposition {
public:
    struct Params {
        int count = 0;             // number of spheres N
        double dieDiameter = 0.0;  // [m] D
        double radius = 0.0;       // [m] sphere radius R
        std::uint64_t seed = 1;    // of the std::mt19937_64 that draws the drop positions
    };

    struct Result {
        std::vector<Eigen::Vector3d> centres;        // [m] in deposition order
        std::vector<std::vector<Support>> supports;  // what each sphere rests on: the floor, or 3 (rarely 2) supports
        long redraws = 0;       // drops abandoned to round-off and drawn again
        long segments = 0;      // rolling stretches over the whole bed
        int maxSegments = 0;    // most rolling stretches of one sphere
    };

    // Throws InputError naming the parameter when count <= 0, sizes are not positive and finite, or
    // R >= D/2.
    explicit BallisticDeposition(Params p);
    const Params& params() const { return params_; }

    Result run() const;

private:
    Params params_;
};

}  // namespace compacta
