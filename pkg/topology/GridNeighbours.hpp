#pragma once
#include "core/Interaction.hpp"
#include "core/Sphere.hpp"

#include <vector>

namespace compacta {

// Every pair with |x_i - x_j| < R_i + R_j + skin, by a uniform cell grid. Always complete, whatever the
// overlaps: the collider's fallback when the triangulation bound no longer holds, and the brute-force-free
// reference the tests compare the triangulation with.
std::vector<CandidatePair> gridPairs(const std::vector<Sphere>& spheres, double skin);

// The same by brute force, O(N^2): for tests and debug checks only.
std::vector<CandidatePair> bruteForcePairs(const std::vector<Sphere>& spheres, double skin);

}  // namespace compacta
