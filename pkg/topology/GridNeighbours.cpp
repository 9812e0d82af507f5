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
// adjacent cells. Particles are counting-sorted by cell (a dense array, no allocation per cell). FIRE
// rebuilds about every 50 of its steps on the 6k bed, so the rebuild is a tenth of a compaction's time.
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

// Each pair is found once: every cell is paired with itself and with its 13 neighbours "ahead" of it, and
// the centres and radii are first copied in cell order, so the inner loops read contiguous memory. The pairs
// are then put in (i, j) order, as the triangulation gives them, by a counting sort on i and an insertion
// sort of each particle's few j. Against visiting all 27 neighbour cells per particle and sorting its list,
// the collider's share of a 6k compaction to rho = 0.95 fell from 17.2 s to 10.6 s (studies/performance.md).
std::vector<CandidatePair> densePairs(const std::vector<Sphere>& spheres, double skin, const CellGrid& g) {
    const int n = static_cast<int>(spheres.size());
    struct Packed {
        double x, y, z, r;
    };
    std::vector<Packed> packed(n);
    for (int e = 0; e < n; ++e) {
        const Sphere& s = spheres[g.order[e]];
        packed[e] = {s.position.x(), s.position.y(), s.position.z(), s.radius};
    }
    auto within = [skin](const Packed& a, const Packed& b) {
        const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z, cutoff = a.r + b.r + skin;
        return dx * dx + dy * dy + dz * dz < cutoff * cutoff;
    };
    std::vector<CandidatePair> found;  // each pair once, as (smaller, larger) particle index
    found.reserve(8 * spheres.size());
    std::vector<int> perParticle(n + 1, 0);
    auto add = [&](int ea, int eb) {
        const int a = g.order[ea], b = g.order[eb];
        found.push_back({std::min(a, b), std::max(a, b)});
        ++perParticle[std::min(a, b) + 1];
    };
    for (int z = 0; z < g.dims.z(); ++z)
        for (int y = 0; y < g.dims.y(); ++y)
            for (int x = 0; x < g.dims.x(); ++x) {
                const int c = g.index(x, y, z);
                const int first = g.start[c], last = g.start[c + 1];
                for (int ea = first; ea < last; ++ea)
                    for (int eb = ea + 1; eb < last; ++eb)
                        if (within(packed[ea], packed[eb])) add(ea, eb);
                for (int dz = 0; dz <= 1; ++dz)
                    for (int dy = dz == 0 ? 0 : -1; dy <= 1; ++dy)
                        for (int dx = (dz == 0 && dy == 0) ? 1 : -1; dx <= 1; ++dx) {
                            const int nx = x + dx, ny = y + dy, nz = z + dz;
                            if (nx < 0 || ny < 0 || nx >= g.dims.x() || ny >= g.dims.y() || nz >= g.dims.z()) continue;
                            const int k = g.index(nx, ny, nz);
                            for (int ea = first; ea < last; ++ea)
                                for (int eb = g.start[k]; eb < g.start[k + 1]; ++eb)
                                    if (within(packed[ea], packed[eb])) add(ea, eb);
                        }
            }
    for (int i = 0; i < n; ++i) perParticle[i + 1] += perParticle[i];
    std::vector<CandidatePair> pairs(found.size());
    std::vector<int> fill(perParticle.begin(), perParticle.end() - 1);
    for (const CandidatePair& p : found) pairs[fill[p.i]++] = p;
    for (int i = 0; i < n; ++i)  // a particle has ~5 candidates j > i: insertion sort
        for (int e = perParticle[i] + 1; e < perParticle[i + 1]; ++e)
            for (int f = e; f > perParticle[i] && pairs[f - 1].j > pairs[f].j; --f) std::swap(pairs[f - 1], pairs[f]);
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
