#include "pkg/topology/TriangulationNeighbours.hpp"

#include "pkg/topology/RegularTriangulation.hpp"
#include "pkg/topology/SameCentres.hpp"

#include <algorithm>

namespace compacta {

TriangulationPairs triangulationPairs(const std::vector<Sphere>& spheres, double skin) {
    using regular::BarePoint;
    using regular::Triangulation;
    using regular::WeightedPoint;
    TriangulationPairs out;
    const int n = static_cast<int>(spheres.size());
    if (n < 2) return out;

    // Duplicates are data, not an error here: the caller falls back to a search that handles them.
    const std::vector<int> repeats = sameCentreAs(spheres);
    std::vector<std::pair<WeightedPoint, int>> points;
    points.reserve(n);
    for (int i = 0; i < n; ++i) {
        const auto& p = spheres[i].position;
        if (repeats[i] >= 0) {
            ++out.duplicatePoints;
            continue;
        }
        const double r = spheres[i].radius;
        points.emplace_back(WeightedPoint(BarePoint(p.x(), p.y(), p.z()), r * r), i);
    }
    Triangulation tri(points.begin(), points.end());
    out.hiddenPoints = static_cast<int>(points.size()) - static_cast<int>(tri.number_of_vertices());

    out.pairs.reserve(tri.number_of_finite_edges());
    for (auto e = tri.finite_edges_begin(); e != tri.finite_edges_end(); ++e) {
        int i = e->first->vertex(e->second)->info();
        int j = e->first->vertex(e->third)->info();
        if (i > j) std::swap(i, j);
        const double cutoff = spheres[i].radius + spheres[j].radius + skin;
        if ((spheres[i].position - spheres[j].position).squaredNorm() < cutoff * cutoff) out.pairs.push_back({i, j});
    }
    // A fixed order makes the Hessian pattern, and so every run, reproducible.
    std::sort(out.pairs.begin(), out.pairs.end(),
              [](const CandidatePair& a, const CandidatePair& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
    return out;
}

}  // namespace compacta
