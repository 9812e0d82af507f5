#include "pkg/topology/PeriodicNeighbours.hpp"

#include "core/Errors.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace compacta {

namespace {
double largestRadius(const std::vector<Sphere>& spheres) {
    double r = 0.0;
    for (const Sphere& s : spheres) r = std::max(r, s.radius);
    return r;
}

// Orders the pairs by (i, j), moving their images along.
PeriodicPairs sorted(PeriodicPairs found) {
    std::vector<std::size_t> order(found.pairs.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const CandidatePair &p = found.pairs[a], &q = found.pairs[b];
        return p.i != q.i ? p.i < q.i : p.j < q.j;
    });
    PeriodicPairs out;
    out.pairs.reserve(order.size());
    out.images.reserve(order.size());
    for (std::size_t k : order) {
        out.pairs.push_back(found.pairs[k]);
        out.images.push_back(found.images[k]);
    }
    return out;
}

// Stores the pair (a, b) whose separation is x_b - x_a + n .* L as (min, max) with the image of the larger.
void add(PeriodicPairs& out, int a, int b, const Eigen::Vector3d& image) {
    if (a < b) {
        out.pairs.push_back({a, b});
        out.images.push_back(image);
    } else {
        out.pairs.push_back({b, a});
        out.images.push_back(-image);
    }
}
}  // namespace

void checkPeriodicCell(const PeriodicCell& cell, const std::vector<Sphere>& spheres, double skin) {
    if (!cell.lengths.allFinite() || !(cell.lengths.minCoeff() > 0.0))
        throw InputError("periodic cell: the lengths must be positive and finite [m]");
    const double cutoff = 2.0 * largestRadius(spheres) + skin;
    if (!(cell.lengths.minCoeff() > 2.0 * cutoff))
        throw InputError("periodic cell: its shortest length (" + std::to_string(cell.lengths.minCoeff()) +
                         " m) must exceed twice the largest diameter plus the skin (" + std::to_string(2.0 * cutoff) +
                         " m), so that a pair touches through one image only");
}

PeriodicPairs periodicBruteForcePairs(const std::vector<Sphere>& spheres, const PeriodicCell& cell, double skin) {
    PeriodicPairs out;
    const int n = static_cast<int>(spheres.size());
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            const Eigen::Vector3d raw = spheres[j].position - spheres[i].position;
            Eigen::Vector3d image;
            for (int d = 0; d < 3; ++d) image[d] = -std::round(raw[d] / cell.lengths[d]);
            const double cutoff = spheres[i].radius + spheres[j].radius + skin;
            if ((raw + cell.translation(image)).squaredNorm() < cutoff * cutoff) add(out, i, j, image);
        }
    return out;
}

// Cells of side >= 2 R_max + skin, at least three along each axis, so the 13 neighbours "ahead" of a cell
// (wrapped at the faces) are distinct cells and every pair within the cutoff is met once, through the one
// image that reaches it.
PeriodicPairs periodicGridPairs(const std::vector<Sphere>& spheres, const PeriodicCell& cell, double skin) {
    const int n = static_cast<int>(spheres.size());
    if (n < 2) return {};
    const double cutoff = 2.0 * largestRadius(spheres) + skin;
    Eigen::Vector3i dims;
    for (int d = 0; d < 3; ++d) dims[d] = static_cast<int>(std::floor(cell.lengths[d] / cutoff));
    if (dims.minCoeff() < 3) return periodicBruteForcePairs(spheres, cell, skin);
    const Eigen::Vector3d side = cell.lengths.cwiseQuotient(dims.cast<double>());

    auto index = [&](int x, int y, int z) { return (z * dims.y() + y) * dims.x() + x; };
    std::vector<int> cellOf(n), start(dims.prod() + 1, 0);
    for (int i = 0; i < n; ++i) {
        int c[3];
        for (int d = 0; d < 3; ++d)
            c[d] = std::clamp(static_cast<int>(spheres[i].position[d] / side[d]), 0, dims[d] - 1);
        cellOf[i] = index(c[0], c[1], c[2]);
        ++start[cellOf[i] + 1];
    }
    for (int c = 0; c < dims.prod(); ++c) start[c + 1] += start[c];
    std::vector<int> order(n), fill(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i) order[fill[cellOf[i]]++] = i;

    PeriodicPairs found;
    auto test = [&](int a, int b, const Eigen::Vector3d& image) {
        const double reach = spheres[a].radius + spheres[b].radius + skin;
        const Eigen::Vector3d d = spheres[b].position - spheres[a].position + cell.translation(image);
        if (d.squaredNorm() < reach * reach) add(found, a, b, image);
    };
    for (int z = 0; z < dims.z(); ++z)
        for (int y = 0; y < dims.y(); ++y)
            for (int x = 0; x < dims.x(); ++x) {
                const int c = index(x, y, z);
                for (int ea = start[c]; ea < start[c + 1]; ++ea)
                    for (int eb = ea + 1; eb < start[c + 1]; ++eb) test(order[ea], order[eb], Eigen::Vector3d::Zero());
                for (int dz = 0; dz <= 1; ++dz)
                    for (int dy = dz == 0 ? 0 : -1; dy <= 1; ++dy)
                        for (int dx = (dz == 0 && dy == 0) ? 1 : -1; dx <= 1; ++dx) {
                            const int to[3] = {x + dx, y + dy, z + dz};
                            int wrapped[3];
                            Eigen::Vector3d image;
                            for (int d = 0; d < 3; ++d) {  // a neighbour past a face is the image across it
                                image[d] = to[d] < 0 ? -1.0 : (to[d] >= dims[d] ? 1.0 : 0.0);
                                wrapped[d] = to[d] - static_cast<int>(image[d]) * dims[d];
                            }
                            const int k = index(wrapped[0], wrapped[1], wrapped[2]);
                            for (int ea = start[c]; ea < start[c + 1]; ++ea)
                                for (int eb = start[k]; eb < start[k + 1]; ++eb) test(order[ea], order[eb], image);
                        }
            }
    return sorted(std::move(found));
}

}  // namespace compacta
