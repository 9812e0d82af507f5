#pragma once
#include "core/Interaction.hpp"
#include "core/Sphere.hpp"

#include <vector>

namespace compacta {

struct TriangulationPairs {
    std::vector<CandidatePair> pairs;  // edges with |x_i - x_j| < R_i + R_j + skin, i < j
    int hiddenPoints = 0;              // spheres the regular triangulation left out (weights hide them)
    int duplicatePoints = 0;           // spheres whose centre coincides with another's
};

// Candidate pairs from the edges of the CGAL regular triangulation of the centres weighted by R^2.
TriangulationPairs triangulationPairs(const std::vector<Sphere>& spheres, double skin);

}  // namespace compacta
