#include "pkg/topology/GridNeighbours.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace compacta {

namespace {
bool withinCutoff(const Sphere& a, const Sphere& b, double skin) {
    const double cutoff = a.radius + b.radius + skin;
    return (a.position - b.position).squaredNorm() < cutoff * cutoff;
}

void sortPairs(std::vector<CandidatePair>& pairs) {
    std::sort(pairs.begin(), pairs.end(),
              [](const CandidatePair& a, const CandidatePair& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
}
}  // namespace

std::vector<CandidatePair> gridPairs(const std::vector<Sphere>& spheres, double skin) {
    std::vector<CandidatePair> pairs;
    const int n = static_cast<int>(spheres.size());
    if (n < 2) return pairs;
    double rMax = 0.0;
    Eigen::Vector3d lo = spheres[0].position;
    for (const Sphere& s : spheres) {
        rMax = std::max(rMax, s.radius);
        lo = lo.cwiseMin(s.position);
    }
    const double cell = 2.0 * rMax + skin;
    auto cellOf = [&](const Eigen::Vector3d& p) {
        return Eigen::Vector3i(static_cast<int>(std::floor((p.x() - lo.x()) / cell)),
                               static_cast<int>(std::floor((p.y() - lo.y()) / cell)),
                               static_cast<int>(std::floor((p.z() - lo.z()) / cell)));
    };
    auto key = [](int x, int y, int z) {
        return (static_cast<std::uint64_t>(x & 0x1FFFFF) << 42) | (static_cast<std::uint64_t>(y & 0x1FFFFF) << 21) |
               static_cast<std::uint64_t>(z & 0x1FFFFF);
    };
    std::unordered_map<std::uint64_t, std::vector<int>> cells;
    cells.reserve(n);
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3i c = cellOf(spheres[i].position);
        cells[key(c.x(), c.y(), c.z())].push_back(i);
    }
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3i c = cellOf(spheres[i].position);
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                    const auto it = cells.find(key(c.x() + dx, c.y() + dy, c.z() + dz));
                    if (it == cells.end()) continue;
                    for (int j : it->second)
                        if (j > i && withinCutoff(spheres[i], spheres[j], skin)) pairs.push_back({i, j});
                }
    }
    sortPairs(pairs);
    return pairs;
}

std::vector<CandidatePair> bruteForcePairs(const std::vector<Sphere>& spheres, double skin) {
    std::vector<CandidatePair> pairs;
    const int n = static_cast<int>(spheres.size());
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
            if (withinCutoff(spheres[i], spheres[j], skin)) pairs.push_back({i, j});
    return pairs;
}

}  // namespace compacta
