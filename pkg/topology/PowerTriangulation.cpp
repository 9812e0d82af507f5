#include "pkg/topology/PowerTriangulation.hpp"

#include "pkg/topology/RegularTriangulation.hpp"

#include <algorithm>
#include <cmath>

namespace compacta {

namespace {
using regular::BarePoint;
using regular::Triangulation;
using regular::WeightedPoint;
}  // namespace

PowerTriangulation::PowerTriangulation(const std::vector<Sphere>& spheres) {
    const int n = static_cast<int>(spheres.size());
    hidden_.assign(n, 1);
    start_.assign(n + 1, 0);
    if (n == 0) return;
    std::vector<std::pair<WeightedPoint, int>> points;
    points.reserve(n);
    for (int i = 0; i < n; ++i) {
        const auto& p = spheres[i].position;
        const double r = spheres[i].radius;
        points.emplace_back(WeightedPoint(BarePoint(p.x(), p.y(), p.z()), r * r), i);
    }
    Triangulation tri(points.begin(), points.end());
    for (auto v = tri.finite_vertices_begin(); v != tri.finite_vertices_end(); ++v) hidden_[v->info()] = 0;

    for (auto e = tri.finite_edges_begin(); e != tri.finite_edges_end(); ++e) {
        ++start_[e->first->vertex(e->second)->info() + 1];
        ++start_[e->first->vertex(e->third)->info() + 1];
    }
    for (int i = 0; i < n; ++i) start_[i + 1] += start_[i];
    adjacent_.resize(start_[n]);
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (auto e = tri.finite_edges_begin(); e != tri.finite_edges_end(); ++e) {
        const int i = e->first->vertex(e->second)->info(), j = e->first->vertex(e->third)->info();
        adjacent_[fill[i]++] = j;
        adjacent_[fill[j]++] = i;
    }

    const auto orthocentre = tri.geom_traits().construct_weighted_circumcenter_3_object();
    tetrahedra_.reserve(tri.number_of_finite_cells());
    for (auto c = tri.finite_cells_begin(); c != tri.finite_cells_end(); ++c) {
        const BarePoint o = orthocentre(c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(),
                                        c->vertex(3)->point());
        Tetrahedron t;
        t.centre = Eigen::Vector3d(o.x(), o.y(), o.z());
        if (!t.centre.allFinite()) continue;  // a flat tetrahedron of a degenerate input
        const Sphere& s0 = spheres[c->vertex(0)->info()];
        t.power = (t.centre - s0.position).squaredNorm() - s0.radius * s0.radius;
        t.hole = INFINITY;
        for (int v = 0; v < 4; ++v) {
            const Sphere& s = spheres[c->vertex(v)->info()];
            t.hole = std::min(t.hole, (t.centre - s.position).norm() - s.radius);
        }
        tetrahedra_.push_back(t);
    }
}

void PowerTriangulation::cutByNeighbours(ConvexCell& cell, int i, const std::vector<Sphere>& spheres,
                                         const std::vector<int>& label,
                                         std::vector<std::pair<double, int>>& scratch) const {
    const Eigen::Vector3d& xi = spheres[i].position;
    const double ri2 = spheres[i].radius * spheres[i].radius;
    scratch.clear();
    for (int k = start_[i]; k < start_[i + 1]; ++k) {
        const int j = adjacent_[k];
        const double len = (spheres[j].position - xi).norm();
        scratch.emplace_back((len * len + ri2 - spheres[j].radius * spheres[j].radius) / (2 * len), j);
    }
    std::sort(scratch.begin(), scratch.end());
    // A plane farther than every vertex cannot cut, nor can any after it (the offsets ascend).
    auto farthest = [&] {
        double m = 0.0;
        for (const auto& p : cell.points()) m = std::max(m, p.squaredNorm());
        return std::sqrt(m);
    };
    double reach = farthest();
    for (const auto& [offset, j] : scratch) {
        if (offset > reach) break;
        if (cell.cut((spheres[j].position - xi).normalized(), offset, label.empty() ? j : label[j])) reach = farthest();
    }
}

}  // namespace compacta
