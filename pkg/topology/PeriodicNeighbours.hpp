#pragma once
#include "core/Interaction.hpp"
#include "core/PeriodicCell.hpp"
#include "core/Sphere.hpp"

#include <Eigen/Core>
#include <vector>

namespace compacta {

// Candidate pairs of a triply periodic cell: every pair whose nearest images lie within R_i + R_j + skin,
// with the image n of j (x_j - x_i + n .* L is the pair's separation). Sorted by (i, j) as gridPairs.
struct PeriodicPairs {
    std::vector<CandidatePair> pairs;
    std::vector<Eigen::Vector3d> images;  // integer components, one per pair
};

// The largest cutoff (2 R_max + skin) a cell can take: each length must exceed twice it, so a pair has at
// most one image within reach. An InputError names the shortest length otherwise.
void checkPeriodicCell(const PeriodicCell& cell, const std::vector<Sphere>& spheres, double skin);

// By a cell grid wrapped at the faces; centres must lie in the cell (PeriodicCell::wrap).
PeriodicPairs periodicGridPairs(const std::vector<Sphere>& spheres, const PeriodicCell& cell, double skin);

// The same by brute force over the minimum image, O(N^2): for tests, for cells too small for a 3-cell grid.
PeriodicPairs periodicBruteForcePairs(const std::vector<Sphere>& spheres, const PeriodicCell& cell, double skin);

}  // namespace compacta
