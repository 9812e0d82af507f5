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

namespace {
// Cells of side 2 r_max + skin over the bounding box: every pair within the cutoff lies in the same or in
// adjacent cells. Particles are counting-sorted by cell (a dense array, no allocation per cell), so a
// rebuild of the 6k bed costs a few milliseconds; FIRE rebuilds every ~100 of its steps.
struct CellGrid {
    Eigen::Vector3i dims;
    std::vector<int> start;   // per cell, first index into `order` (size cells + 1)
    std::vector<int> order;   // particle indices sorted by cell
    std::vector<int> cellOfParticle;

    int index(int x, int y, int z) const { return (z * dims.y() + y) * dims.x() + x; }
};

// False when the box holds too many cells for a dense array (a far-flung particle): use the hash map.
bool buildDense(const std::vector<Sphere>& spheres, double skin, CellGrid& g) {
    const int n = static_cast<int>(spheres.size());
    double rMax = 0.0;
    Eigen::Vector3d lo = spheres[0].position, hi = spheres[0].position;
    for (const Sphere& s : spheres) {
        rMax = std::max(rMax, s.radius);
        lo = lo.cwiseMin(s.position);
        hi = hi.cwiseMax(s.position);
    }
    const double cell = 2.0 * rMax + skin;
    const Eigen::Vector3d extent = (hi - lo) / cell;
    const double cells = (std::floor(extent.x()) + 1) * (std::floor(extent.y()) + 1) * (std::floor(extent.z()) + 1);
    if (!(cells <= 8.0 * n + 4096.0)) return false;
    g.dims = Eigen::Vector3i(int(extent.x()) + 1, int(extent.y()) + 1, int(extent.z()) + 1);
    const int total = g.dims.prod();
    g.start.assign(total + 1, 0);
    g.cellOfParticle.resize(n);
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d r = (spheres[i].position - lo) / cell;
        const int c = g.index(std::min(int(r.x()), g.dims.x() - 1), std::min(int(r.y()), g.dims.y() - 1),
                              std::min(int(r.z()), g.dims.z() - 1));
        g.cellOfParticle[i] = c;
        ++g.start[c + 1];
    }
    for (int c = 0; c < total; ++c) g.start[c + 1] += g.start[c];
    g.order.resize(n);
    std::vector<int> fill(g.start.begin(), g.start.end() - 1);
    for (int i = 0; i < n; ++i) g.order[fill[g.cellOfParticle[i]]++] = i;
    return true;
}

std::vector<CandidatePair> densePairs(const std::vector<Sphere>& spheres, double skin, const CellGrid& g) {
    std::vector<CandidatePair> pairs;
    pairs.reserve(8 * spheres.size());
    std::vector<int> mine;
    for (int i = 0; i < static_cast<int>(spheres.size()); ++i) {
        const int c = g.cellOfParticle[i];
        const int cx = c % g.dims.x(), cy = (c / g.dims.x()) % g.dims.y(), cz = c / (g.dims.x() * g.dims.y());
        mine.clear();
        for (int z = std::max(cz - 1, 0); z <= std::min(cz + 1, g.dims.z() - 1); ++z)
            for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, g.dims.y() - 1); ++y)
                for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, g.dims.x() - 1); ++x) {
                    const int k = g.index(x, y, z);
                    for (int e = g.start[k]; e < g.start[k + 1]; ++e) {
                        const int j = g.order[e];
                        if (j > i && withinCutoff(spheres[i], spheres[j], skin)) mine.push_back(j);
                    }
                }
        std::sort(mine.begin(), mine.end());  // pairs ordered by (i, j), as the triangulation gives them
        for (int j : mine) pairs.push_back({i, j});
    }
    return pairs;
}

std::vector<CandidatePair> hashedPairs(const std::vector<Sphere>& spheres, double skin) {
    std::vector<CandidatePair> pairs;
    const int n = static_cast<int>(spheres.size());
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

}  // namespace

std::vector<CandidatePair> gridPairs(const std::vector<Sphere>& spheres, double skin) {
    if (spheres.size() < 2) return {};
    CellGrid grid;
    return buildDense(spheres, skin, grid) ? densePairs(spheres, skin, grid) : hashedPairs(spheres, skin);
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
