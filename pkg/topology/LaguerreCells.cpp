#include "pkg/topology/LaguerreCells.hpp"

#include "core/Errors.hpp"
#include "pkg/relax/Threads.hpp"
#include "pkg/topology/ConvexCell.hpp"
#include "pkg/topology/PowerTriangulation.hpp"
#include "pkg/topology/SameCentres.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>

namespace compacta {

namespace {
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

void checkFinite(const std::vector<Sphere>& spheres) {
    for (std::size_t i = 0; i < spheres.size(); ++i)
        if (!spheres[i].position.allFinite() || !std::isfinite(spheres[i].radius) || spheres[i].radius < 0)
            throw InputError("Laguerre cells: particle " + std::to_string(i) + " has a non-finite centre or a radius "
                             "that is negative or not finite");
}

void checkDistinct(const std::vector<Sphere>& spheres) {
    const std::vector<int> repeats = sameCentreAs(spheres);
    for (std::size_t i = 0; i < repeats.size(); ++i)
        if (repeats[i] >= 0)
            throw InputError("Laguerre cells: particles " + std::to_string(repeats[i]) + " and " + std::to_string(i) +
                             " have the same centre, so their cells are not defined");
}

void checkInDie(const std::vector<Sphere>& spheres, const LaguerreCells::Die& die) {
    const double inradius = die.radius * std::cos(kPi / die.facets);
    for (std::size_t i = 0; i < spheres.size(); ++i) {
        const auto& p = spheres[i].position;
        const Eigen::Vector2d radial(p.x() - die.axis.x(), p.y() - die.axis.y());
        const int k = sectorOf(radial.x(), radial.y(), die.facets);
        if (facetNormal(k, die.facets).dot(radial) > inradius || p.z() < die.lowerZ || p.z() > die.upperZ)
            throw InputError("Laguerre cells: the centre of particle " + std::to_string(i) +
                             " lies outside the die (faceted with " + std::to_string(die.facets) + " sides)");
    }
}

// The largest ball about v whose centres could cut a cell with vertex v: power pi(v) + R_max^2.
bool insideExtendedBox(const Eigen::Vector3d& v, double power, double maxRadius, const Eigen::Vector3d& box,
                       double margin) {
    const double reach = std::sqrt(std::max(0.0, power + maxRadius * maxRadius));
    for (int a = 0; a < 3; ++a)
        if (v[a] - reach < -margin || v[a] + reach > box[a] + margin) return false;
    return true;
}
}  // namespace

void LaguerreCells::store(int i, const ConvexCell& cell, const Sphere& sphere,
                          std::vector<std::pair<int, double>>& faces) {
    volume_[i] = cell.volume();
    centroid_[i] = cell.centroid() + sphere.position;
    ballVolume_[i] = cell.ballVolume(sphere.radius);
    cell.labelledAreas(1e-12 * std::pow(volume_[i], 2.0 / 3.0), faces);
}

void LaguerreCells::collectFaces(const std::vector<std::vector<std::pair<int, double>>>& faces) {
    const int n = static_cast<int>(faces.size());
    faceStart_.assign(n + 1, 0);
    for (int i = 0; i < n; ++i) faceStart_[i + 1] = faceStart_[i] + static_cast<int>(faces[i].size());
    faceLabel_.clear();
    faceArea_.clear();
    faceLabel_.reserve(faceStart_[n]);
    faceArea_.reserve(faceStart_[n]);
    for (const auto& list : faces)
        for (const auto& [label, area] : list) {
            faceLabel_.push_back(label);
            faceArea_.push_back(area);
        }
}

LaguerreCells::LaguerreCells(const std::vector<Sphere>& spheres, const Die& die) {
    checkDie(die);
    checkFinite(spheres);
    checkInDie(spheres, die);
    checkDistinct(spheres);
    domainVolume_ = 0.5 * die.facets * die.radius * die.radius * std::sin(2 * kPi / die.facets) *
                    (die.upperZ - die.lowerZ);
    const int n = static_cast<int>(spheres.size());
    volume_.assign(n, 0.0);
    ballVolume_.assign(n, 0.0);
    centroid_.assign(n, Eigen::Vector3d::Zero());
    hidden_.assign(n, 1);
    faceStart_.assign(n + 1, 0);
    if (n == 0) return;

    const auto t0 = Clock::now();
    const PowerTriangulation tri(spheres);
    for (int i = 0; i < n; ++i) hidden_[i] = tri.hidden(i);
    // Pores: orthocentres of the finite tetrahedra that lie inside the die (the true cylinder).
    for (const auto& t : tri.tetrahedra()) {
        const auto& c = t.centre;
        if (c.z() < die.lowerZ || c.z() > die.upperZ || std::hypot(c.x() - die.axis.x(), c.y() - die.axis.y()) > die.radius)
            continue;
        poreCentre_.push_back(c);
        porePower_.push_back(t.power);
        poreHole_.push_back(t.hole);
    }
    triangulationSeconds_ = secondsSince(t0);

    // Cells, each on its own: any thread count gives the same bits.
    const auto t1 = Clock::now();
    const double inradius = die.radius * std::cos(kPi / die.facets);
    const double tolerance = 1e-10 * std::cbrt(domainVolume_ / n);
    const double halfBox = 1.01 * die.radius;  // strictly outside the polygon, so the facets remove its sides
    const Eigen::Vector3d lo(die.axis.x() - halfBox, die.axis.y() - halfBox, die.lowerZ);
    const Eigen::Vector3d hi(die.axis.x() + halfBox, die.axis.y() + halfBox, die.upperZ);
    const int labels[6] = {kDieWall, kDieWall, kDieWall, kDieWall, kLowerPunch, kUpperPunch};
    const std::vector<int> identity;
    std::vector<std::vector<std::pair<int, double>>> faces(n);
#pragma omp parallel num_threads(threads())
    {
        ConvexCell cell;
        std::vector<std::pair<double, int>> scratch;
        std::vector<char> facetCut(die.facets);
#pragma omp for schedule(dynamic, 64)
        for (int i = 0; i < n; ++i) {
            if (hidden_[i]) continue;
            const Eigen::Vector3d xi = spheres[i].position;
            cell.resetBox(lo - xi, hi - xi, labels, tolerance);
            tri.cutByNeighbours(cell, i, spheres, identity, scratch);
            // The wall: every facet whose sector holds a vertex outside it, until none is left.
            std::fill(facetCut.begin(), facetCut.end(), 0);
            const Eigen::Vector2d xr(xi.x() - die.axis.x(), xi.y() - die.axis.y());
            for (bool again = true; again && !cell.empty();) {
                again = false;
                for (const auto& p : cell.points()) {
                    const Eigen::Vector2d radial = xr + Eigen::Vector2d(p.x(), p.y());
                    if (radial.squaredNorm() <= inradius * inradius) continue;
                    const int k = sectorOf(radial.x(), radial.y(), die.facets);
                    const Eigen::Vector2d nk = facetNormal(k, die.facets);
                    if (facetCut[k] || nk.dot(radial) <= inradius + tolerance) continue;
                    facetCut[k] = 1;
                    cell.cut(Eigen::Vector3d(nk.x(), nk.y(), 0.0), inradius - nk.dot(xr), kDieWall);
                    again = true;
                    break;  // the points moved
                }
            }
            if (cell.empty()) {  // the power cell lies beyond a wall
                hidden_[i] = 1;
                continue;
            }
            store(i, cell, spheres[i], faces[i]);
        }
    }
    collectFaces(faces);
    cellSeconds_ = secondsSince(t1);
}

LaguerreCells::LaguerreCells(const std::vector<Sphere>& spheres, const Eigen::Vector3d& box) {
    if (!box.allFinite() || !(box.minCoeff() > 0))
        throw InputError("Laguerre cells: the periodic cell's lengths must be positive and finite");
    checkFinite(spheres);
    domainVolume_ = box.prod();
    std::vector<Sphere> wrapped(spheres);
    for (auto& s : wrapped)
        for (int a = 0; a < 3; ++a) {
            s.position[a] -= box[a] * std::floor(s.position[a] / box[a]);
            if (s.position[a] >= box[a]) s.position[a] = 0.0;  // round-off of a centre just below 0
        }
    checkDistinct(wrapped);
    const int n = static_cast<int>(spheres.size());
    if (n == 0) {
        faceStart_.assign(1, 0);
        return;
    }
    double maxRadius = 0.0;
    for (const auto& s : spheres) maxRadius = std::max(maxRadius, s.radius);
    double margin = 3.0 * std::cbrt(domainVolume_ / n) + 2.0 * maxRadius;
    for (int attempt = 0; !periodicAttempt(wrapped, box, margin); ++attempt) {
        if (attempt == 6)
            throw InputError("Laguerre cells: no margin of periodic images up to " + std::to_string(margin) +
                             " m completes the cells (too few particles for the cell?)");
        margin *= 2;
    }
}

bool LaguerreCells::periodicAttempt(const std::vector<Sphere>& spheres, const Eigen::Vector3d& box, double margin) {
    const auto t0 = Clock::now();
    const int n = static_cast<int>(spheres.size());
    std::vector<Sphere> all(spheres);
    std::vector<int> original(n);
    for (int i = 0; i < n; ++i) original[i] = i;
    int reach[3];
    for (int a = 0; a < 3; ++a) reach[a] = static_cast<int>(std::ceil(margin / box[a]));
    for (int i = 0; i < n; ++i)
        for (int ix = -reach[0]; ix <= reach[0]; ++ix)
            for (int iy = -reach[1]; iy <= reach[1]; ++iy)
                for (int iz = -reach[2]; iz <= reach[2]; ++iz) {
                    if (ix == 0 && iy == 0 && iz == 0) continue;
                    const Eigen::Vector3d p = spheres[i].position + Eigen::Vector3d(ix, iy, iz).cwiseProduct(box);
                    if ((p.array() < -margin).any() || (p.array() > box.array() + margin).any()) continue;
                    all.push_back({p, spheres[i].radius});
                    original.push_back(i);
                }
    double maxRadius = 0.0;
    for (const auto& s : spheres) maxRadius = std::max(maxRadius, s.radius);
    const PowerTriangulation tri(all);
    volume_.assign(n, 0.0);
    ballVolume_.assign(n, 0.0);
    centroid_.assign(n, Eigen::Vector3d::Zero());
    hidden_.assign(n, 1);
    poreCentre_.clear();
    porePower_.clear();
    poreHole_.clear();
    for (const auto& t : tri.tetrahedra()) {
        if ((t.centre.array() < 0).any() || (t.centre.array() >= box.array()).any()) continue;
        if (!insideExtendedBox(t.centre, t.power, maxRadius, box, margin)) return false;
        poreCentre_.push_back(t.centre);
        porePower_.push_back(t.power);
        poreHole_.push_back(t.hole);
    }
    triangulationSeconds_ = secondsSince(t0);

    const auto t1 = Clock::now();
    constexpr int kOutside = -4;  // the starting box: a face of it left over means the margin was short
    const int labels[6] = {kOutside, kOutside, kOutside, kOutside, kOutside, kOutside};
    const Eigen::Vector3d lo = Eigen::Vector3d::Constant(-margin), hi = box + Eigen::Vector3d::Constant(margin);
    const double tolerance = 1e-10 * std::cbrt(domainVolume_ / n);
    std::vector<std::vector<std::pair<int, double>>> faces(n);
    bool complete = true;
#pragma omp parallel num_threads(threads()) reduction(&& : complete)
    {
        ConvexCell cell;
        std::vector<std::pair<double, int>> scratch;
#pragma omp for schedule(dynamic, 64)
        for (int i = 0; i < n; ++i) {
            if (tri.hidden(i)) continue;
            const Sphere& s = spheres[i];
            cell.resetBox(lo - s.position, hi - s.position, labels, tolerance);
            tri.cutByNeighbours(cell, i, all, original, scratch);
            for (const auto& f : cell.faces()) complete = complete && f.label != kOutside;
            for (const auto& v : cell.points())
                complete = complete && insideExtendedBox(v + s.position, v.squaredNorm() - s.radius * s.radius,
                                                         maxRadius, box, margin);
            if (cell.empty()) continue;
            hidden_[i] = 0;
            store(i, cell, s, faces[i]);
        }
    }
    if (!complete) return false;
    collectFaces(faces);
    cellSeconds_ = secondsSince(t1);
    return true;
}

}  // namespace compacta
