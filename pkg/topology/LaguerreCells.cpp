#include "pkg/topology/LaguerreCells.hpp"

#include "core/Errors.hpp"
#include "pkg/relax/Threads.hpp"
#include "pkg/topology/ConvexCell.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <utility>

namespace compacta {

namespace {
// The same triangulation as the candidate search (TriangulationNeighbours.cpp): centres weighted by R^2.
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<int, Kernel,
                                                               CGAL::Regular_triangulation_vertex_base_3<Kernel>>;
using CellBase = CGAL::Regular_triangulation_cell_base_3<Kernel>;
using Tds = CGAL::Triangulation_data_structure_3<VertexBase, CellBase>;
using Triangulation = CGAL::Regular_triangulation_3<Kernel, Tds>;
using WeightedPoint = Triangulation::Weighted_point;
using BarePoint = Kernel::Point_3;
using Clock = std::chrono::steady_clock;

constexpr double kPi = 3.14159265358979323846;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void checkDie(const LaguerreCells::Die& die) {
    if (!(std::isfinite(die.radius) && die.radius > 0))
        throw InputError("Laguerre cells: the die radius must be positive and finite, got " + std::to_string(die.radius));
    if (!(std::isfinite(die.lowerZ) && std::isfinite(die.upperZ) && die.upperZ > die.lowerZ))
        throw InputError("Laguerre cells: the upper punch must be above the lower one (lower_z " +
                         std::to_string(die.lowerZ) + ", upper_z " + std::to_string(die.upperZ) + ")");
    if (!std::isfinite(die.axis.x()) || !std::isfinite(die.axis.y()))
        throw InputError("Laguerre cells: the die axis must be finite");
    if (die.facets < 8 || die.facets > (1 << 20))
        throw InputError("Laguerre cells: facets must be in [8, 1048576], got " + std::to_string(die.facets));
}

// The facet whose angular sector holds the direction (x, y) from the axis.
int sectorOf(double x, double y, int facets) {
    double angle = std::atan2(y, x);
    if (angle < 0) angle += 2 * kPi;
    const int k = static_cast<int>(angle / (2 * kPi / facets));
    return std::min(k, facets - 1);
}

Eigen::Vector2d facetNormal(int k, int facets) {
    const double angle = 2 * kPi * (k + 0.5) / facets;
    return {std::cos(angle), std::sin(angle)};
}

void checkSpheres(const std::vector<Sphere>& spheres, const LaguerreCells::Die& die) {
    const double inradius = die.radius * std::cos(kPi / die.facets);
    std::map<std::tuple<double, double, double>, int> seen;
    for (std::size_t i = 0; i < spheres.size(); ++i) {
        const auto& p = spheres[i].position;
        const double r = spheres[i].radius;
        if (!p.allFinite() || !std::isfinite(r) || r < 0)
            throw InputError("Laguerre cells: particle " + std::to_string(i) + " has a non-finite centre or a radius "
                             "that is negative or not finite");
        const Eigen::Vector2d radial(p.x() - die.axis.x(), p.y() - die.axis.y());
        const int k = sectorOf(radial.x(), radial.y(), die.facets);
        if (facetNormal(k, die.facets).dot(radial) > inradius || p.z() < die.lowerZ || p.z() > die.upperZ)
            throw InputError("Laguerre cells: the centre of particle " + std::to_string(i) +
                             " lies outside the die (faceted with " + std::to_string(die.facets) + " sides)");
        const auto [it, fresh] = seen.emplace(std::make_tuple(p.x(), p.y(), p.z()), static_cast<int>(i));
        if (!fresh)
            throw InputError("Laguerre cells: particles " + std::to_string(it->second) + " and " + std::to_string(i) +
                             " have the same centre, so their cells are not defined");
    }
}
}  // namespace

double LaguerreCells::dieVolume() const {
    return 0.5 * die_.facets * die_.radius * die_.radius * std::sin(2 * kPi / die_.facets) * (die_.upperZ - die_.lowerZ);
}

LaguerreCells::LaguerreCells(const std::vector<Sphere>& spheres, const Die& die) : die_(die) {
    checkDie(die);
    checkSpheres(spheres, die);
    const int n = static_cast<int>(spheres.size());
    volume_.assign(n, 0.0);
    ballVolume_.assign(n, 0.0);
    centroid_.assign(n, Eigen::Vector3d::Zero());
    hidden_.assign(n, 1);
    faceStart_.assign(n + 1, 0);
    if (n == 0) return;

    const auto t0 = Clock::now();
    std::vector<std::pair<WeightedPoint, int>> points;
    points.reserve(n);
    for (int i = 0; i < n; ++i) {
        const auto& p = spheres[i].position;
        const double r = spheres[i].radius;
        points.emplace_back(WeightedPoint(BarePoint(p.x(), p.y(), p.z()), r * r), i);
    }
    Triangulation tri(points.begin(), points.end());
    for (auto v = tri.finite_vertices_begin(); v != tri.finite_vertices_end(); ++v) hidden_[v->info()] = 0;

    // Neighbour lists (compressed rows) from the finite edges.
    std::vector<int> start(n + 1, 0), adjacent;
    for (auto e = tri.finite_edges_begin(); e != tri.finite_edges_end(); ++e) {
        ++start[e->first->vertex(e->second)->info() + 1];
        ++start[e->first->vertex(e->third)->info() + 1];
    }
    for (int i = 0; i < n; ++i) start[i + 1] += start[i];
    adjacent.resize(start[n]);
    {
        std::vector<int> fill(start.begin(), start.end() - 1);
        for (auto e = tri.finite_edges_begin(); e != tri.finite_edges_end(); ++e) {
            const int i = e->first->vertex(e->second)->info(), j = e->first->vertex(e->third)->info();
            adjacent[fill[i]++] = j;
            adjacent[fill[j]++] = i;
        }
    }

    // Pores: orthocentres of the finite tetrahedra that lie inside the die (the true cylinder).
    const auto orthocentre = tri.geom_traits().construct_weighted_circumcenter_3_object();
    for (auto c = tri.finite_cells_begin(); c != tri.finite_cells_end(); ++c) {
        const auto& p0 = c->vertex(0)->point();
        const BarePoint o = orthocentre(p0, c->vertex(1)->point(), c->vertex(2)->point(), c->vertex(3)->point());
        const Eigen::Vector3d centre(o.x(), o.y(), o.z());
        if (!centre.allFinite() || centre.z() < die.lowerZ || centre.z() > die.upperZ ||
            std::hypot(centre.x() - die.axis.x(), centre.y() - die.axis.y()) > die.radius)
            continue;
        const Eigen::Vector3d x0(p0.point().x(), p0.point().y(), p0.point().z());
        poreCentre_.push_back(centre);
        porePower_.push_back((centre - x0).squaredNorm() - p0.weight());
    }
    triangulationSeconds_ = secondsSince(t0);

    // Cells, each on its own: any thread count gives the same bits.
    const auto t1 = Clock::now();
    const double inradius = die.radius * std::cos(kPi / die.facets);
    const double spacing = std::cbrt(dieVolume() / n);
    const double tolerance = 1e-10 * spacing;
    const double halfBox = 1.01 * die.radius;  // strictly outside the polygon, so the facets remove its sides
    std::vector<std::vector<std::pair<int, double>>> faces(n);
#pragma omp parallel num_threads(threads())
    {
        ConvexCell cell;
        std::vector<std::pair<double, int>> planes;
        std::vector<char> facetCut(die.facets);
#pragma omp for schedule(dynamic, 64)
        for (int i = 0; i < n; ++i) {
            if (hidden_[i]) continue;
            const Eigen::Vector3d xi = spheres[i].position;
            const double ri2 = spheres[i].radius * spheres[i].radius;
            const Eigen::Vector3d lo(die.axis.x() - halfBox, die.axis.y() - halfBox, die.lowerZ);
            const Eigen::Vector3d hi(die.axis.x() + halfBox, die.axis.y() + halfBox, die.upperZ);
            const int labels[6] = {kDieWall, kDieWall, kDieWall, kDieWall, kLowerPunch, kUpperPunch};
            cell.resetBox(lo - xi, hi - xi, labels, tolerance);
            // Radical plane with j, relative to x_i: 2 x.d = |d|^2 + R_i^2 - R_j^2.
            planes.clear();
            for (int k = start[i]; k < start[i + 1]; ++k) {
                const int j = adjacent[k];
                const Eigen::Vector3d d = spheres[j].position - xi;
                const double len = d.norm();
                planes.emplace_back((len * len + ri2 - spheres[j].radius * spheres[j].radius) / (2 * len), j);
            }
            std::sort(planes.begin(), planes.end());  // nearest first: later planes mostly miss the cell
            for (const auto& [offset, j] : planes)
                cell.cut((spheres[j].position - xi).normalized(), offset, j);

            // The wall: every facet whose sector holds a vertex outside it, until none is left.
            std::fill(facetCut.begin(), facetCut.end(), 0);
            for (bool again = true; again && !cell.empty();) {
                again = false;
                for (const auto& p : cell.points()) {
                    const Eigen::Vector2d radial(p.x() + xi.x() - die.axis.x(), p.y() + xi.y() - die.axis.y());
                    if (radial.squaredNorm() <= inradius * inradius) continue;
                    const int k = sectorOf(radial.x(), radial.y(), die.facets);
                    const Eigen::Vector2d nk = facetNormal(k, die.facets);
                    if (facetCut[k] || nk.dot(radial) <= inradius + tolerance) continue;
                    facetCut[k] = 1;
                    const Eigen::Vector2d xr(xi.x() - die.axis.x(), xi.y() - die.axis.y());
                    cell.cut(Eigen::Vector3d(nk.x(), nk.y(), 0.0), inradius - nk.dot(xr), kDieWall);
                    again = true;
                    break;  // the points moved
                }
            }
            if (cell.empty()) {  // the power cell lies beyond a wall
                hidden_[i] = 1;
                continue;
            }
            volume_[i] = cell.volume();
            centroid_[i] = cell.centroid() + xi;
            ballVolume_[i] = cell.ballVolume(spheres[i].radius);
            const double smallest = 1e-12 * std::pow(volume_[i], 2.0 / 3.0);
            // One entry per label (the facets of the wall add up to one die face).
            auto& out = faces[i];
            for (const auto& f : cell.faces()) {
                const double area = cell.faceArea(f);
                auto it = std::find_if(out.begin(), out.end(), [&](const auto& e) { return e.first == f.label; });
                if (it == out.end())
                    out.emplace_back(f.label, area);
                else
                    it->second += area;
            }
            out.erase(std::remove_if(out.begin(), out.end(), [&](const auto& e) { return e.second <= smallest; }),
                      out.end());
            std::sort(out.begin(), out.end());
        }
    }
    for (int i = 0; i < n; ++i) faceStart_[i + 1] = faceStart_[i] + static_cast<int>(faces[i].size());
    faceLabel_.reserve(faceStart_[n]);
    faceArea_.reserve(faceStart_[n]);
    for (const auto& list : faces)
        for (const auto& [label, area] : list) {
            faceLabel_.push_back(label);
            faceArea_.push_back(area);
        }
    cellSeconds_ = secondsSince(t1);
}

}  // namespace compacta
