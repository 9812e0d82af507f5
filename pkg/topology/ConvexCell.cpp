#include "pkg/topology/ConvexCell.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace compacta {

using Eigen::Vector3d;

void ConvexCell::resetBox(const Vector3d& lo, const Vector3d& hi, const int labels[6], double tolerance) {
    tolerance_ = tolerance;
    faces_.clear();
    points_.clear();
    // Corner k has x = hi if bit 0 is set, y = hi if bit 1, z = hi if bit 2.
    auto corner = [&](int k) {
        return Vector3d(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
    };
    // Each face's corners counter-clockwise seen from outside.
    static const int quad[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    for (int f = 0; f < 6; ++f) {
        Face face;
        const int axis = f / 2;
        const bool upper = f % 2 == 1;
        face.normal = Vector3d::Zero();
        face.normal[axis] = upper ? 1.0 : -1.0;
        face.offset = upper ? hi[axis] : -lo[axis];
        face.label = labels[f];
        face.first = static_cast<int>(points_.size());
        face.count = 4;
        for (int k : quad[f]) points_.push_back(corner(k));
        faces_.push_back(face);
    }
}

bool ConvexCell::cut(const Vector3d& normal, double offset, int label) {
    if (faces_.empty()) return false;
    const int np = static_cast<int>(points_.size());
    distance_.resize(np);
    double dmax = -INFINITY, dmin = INFINITY;
    for (int k = 0; k < np; ++k) {
        distance_[k] = normal.dot(points_[k]) - offset;
        dmax = std::max(dmax, distance_[k]);
        dmin = std::min(dmin, distance_[k]);
    }
    if (dmax <= tolerance_) return false;
    if (dmin >= -tolerance_) {  // nothing strictly inside: the cell is gone
        faces_.clear();
        points_.clear();
        return true;
    }
    scratchFaces_.clear();
    scratchPoints_.clear();
    cap_.clear();
    const double tol = tolerance_;
    for (const Face& f : faces_) {
        Face out = f;
        out.first = static_cast<int>(scratchPoints_.size());
        for (int k = 0; k < f.count; ++k) {
            const int ia = f.first + k, ib = f.first + (k + 1) % f.count;
            const double da = distance_[ia], db = distance_[ib];
            if (da <= tol) scratchPoints_.push_back(points_[ia]);
            if (std::abs(da) <= tol) cap_.push_back(points_[ia]);
            if ((da < -tol && db > tol) || (da > tol && db < -tol)) {
                // From the inside end, so the two faces sharing this edge compute the same point.
                const Vector3d x = da < 0 ? Vector3d(points_[ia] + (da / (da - db)) * (points_[ib] - points_[ia]))
                                          : Vector3d(points_[ib] + (db / (db - da)) * (points_[ia] - points_[ib]));
                scratchPoints_.push_back(x);
                cap_.push_back(x);
            }
        }
        out.count = static_cast<int>(scratchPoints_.size()) - out.first;
        if (out.count >= 3)
            scratchFaces_.push_back(out);
        else
            scratchPoints_.resize(out.first);
    }
    closeCap(normal, offset, label);
    std::swap(faces_, scratchFaces_);
    std::swap(points_, scratchPoints_);
    if (faces_.size() < 4) {  // a flat remnant: no volume
        faces_.clear();
        points_.clear();
    }
    return true;
}

// The new face: the cut's points ordered by angle about their mean, counter-clockwise about the normal.
void ConvexCell::closeCap(const Vector3d& normal, double offset, int label) {
    if (cap_.size() < 3) return;
    Vector3d mean = Vector3d::Zero();
    for (const auto& p : cap_) mean += p;
    mean /= static_cast<double>(cap_.size());
    const Vector3d u = normal.unitOrthogonal();
    const Vector3d v = normal.cross(u);
    std::vector<std::pair<double, int>> order(cap_.size());
    for (std::size_t k = 0; k < cap_.size(); ++k) {
        const Vector3d d = cap_[k] - mean;
        order[k] = {std::atan2(d.dot(v), d.dot(u)), static_cast<int>(k)};
    }
    std::sort(order.begin(), order.end());
    Face face;
    face.normal = normal;
    face.offset = offset;
    face.label = label;
    face.first = static_cast<int>(scratchPoints_.size());
    const double tol2 = tolerance_ * tolerance_;
    for (const auto& [angle, k] : order) {
        (void)angle;
        const Vector3d& p = cap_[k];
        if (static_cast<int>(scratchPoints_.size()) > face.first && (scratchPoints_.back() - p).squaredNorm() <= tol2)
            continue;  // the same vertex reached from its other face
        scratchPoints_.push_back(p);
    }
    while (static_cast<int>(scratchPoints_.size()) - face.first > 1 &&
           (scratchPoints_.back() - scratchPoints_[face.first]).squaredNorm() <= tol2)
        scratchPoints_.pop_back();
    face.count = static_cast<int>(scratchPoints_.size()) - face.first;
    if (face.count >= 3)
        scratchFaces_.push_back(face);
    else
        scratchPoints_.resize(face.first);
}

double ConvexCell::faceArea(const Face& f) const {
    Vector3d sum = Vector3d::Zero();
    const Vector3d& p0 = points_[f.first];
    for (int k = 1; k + 1 < f.count; ++k)
        sum += (points_[f.first + k] - p0).cross(points_[f.first + k + 1] - p0);
    return 0.5 * std::abs(sum.dot(f.normal));
}

void ConvexCell::labelledAreas(double smallest, std::vector<std::pair<int, double>>& out) const {
    out.clear();
    for (const auto& f : faces_) {
        const double area = faceArea(f);
        auto it = std::find_if(out.begin(), out.end(), [&](const auto& e) { return e.first == f.label; });
        if (it == out.end())
            out.emplace_back(f.label, area);
        else
            it->second += area;
    }
    out.erase(std::remove_if(out.begin(), out.end(), [&](const auto& e) { return e.second <= smallest; }), out.end());
    std::sort(out.begin(), out.end());
}

double ConvexCell::volume() const {
    double v = 0.0;
    for (const Face& f : faces_) {
        const Vector3d& p0 = points_[f.first];
        for (int k = 1; k + 1 < f.count; ++k) v += p0.dot(points_[f.first + k].cross(points_[f.first + k + 1]));
    }
    return v / 6.0;
}

Vector3d ConvexCell::centroid() const {
    double v = 0.0;
    Vector3d m = Vector3d::Zero();
    for (const Face& f : faces_) {
        const Vector3d& p0 = points_[f.first];
        for (int k = 1; k + 1 < f.count; ++k) {
            const Vector3d& a = points_[f.first + k];
            const Vector3d& b = points_[f.first + k + 1];
            const double t = p0.dot(a.cross(b));  // 6 x the volume of the tetrahedron (origin, p0, a, b)
            v += t;
            m += t * (p0 + a + b);
        }
    }
    return v > 0 ? Vector3d(m / (4.0 * v)) : Vector3d::Zero();
}

double rightTriangleSolidAngle(double h, double d, double s) {
    if (!(h > 0) || !(d > 0) || !(s > 0)) return 0.0;
    const double phi1 = std::atan2(s, d);
    return phi1 - std::asin(std::min(1.0, h * std::sin(phi1) / std::sqrt(h * h + d * d)));
}

double ballRightTriangleCone(double r, double h, double d, double s) {
    if (!(h > 0) || !(d > 0) || !(s > 0) || !(r > 0)) return 0.0;
    // In polar coordinates (rho, phi) of the plane about the foot (0, 0, h), the ray to a point at rho leaves
    // the ball at r when h^2 + rho^2 > r^2: the cone holds h/3 per unit area inside the ball's disc of the
    // plane (radius rho_c) and h r^3 / (3 (h^2 + rho^2)^(3/2)) outside it. The triangle spans phi in
    // [0, phi1], rho in [0, d / cos phi]; both integrals are elementary.
    const double phi1 = std::atan2(s, d);
    const double rhoC = h < r ? std::sqrt(r * r - h * h) : 0.0;
    const double rC = h < r ? r : h;  // sqrt(h^2 + rho_c^2)
    const double phiC = d < rhoC ? std::min(phi1, std::acos(d / rhoC)) : 0.0;
    double v = h / 6.0 * d * d * std::tan(phiC);  // the part of the triangle inside the disc
    if (phiC < phi1) {
        const double a = std::sqrt(h * h + d * d);
        const double asinDiff = std::asin(std::min(1.0, h * std::sin(phi1) / a)) -
                                std::asin(std::min(1.0, h * std::sin(phiC) / a));
        v += h / 6.0 * rhoC * rhoC * (phi1 - phiC) + r * r * r / 3.0 * (h * (phi1 - phiC) / rC - asinDiff);
    }
    return v;
}

double ConvexCell::ballVolume(double r) const {
    if (!(r > 0) || faces_.empty()) return 0.0;
    // With the centre strictly inside, a face at distance h >= r holds the ball's cone whole: (r^3/3) x its
    // solid angle. So V = 4/3 pi r^3 + sum over the near faces of (cone volume - r^3/3 x solid angle), which
    // skips the far faces (most of them, and all the die's facets away from the sphere) and their round-off.
    bool inside = true;
    for (const Face& f : faces_) inside = inside && f.offset > 0;
    double total = inside ? 4.0 / 3.0 * 3.14159265358979323846 * r * r * r : 0.0;
    for (const Face& f : faces_) {
        const double h = f.offset;  // the origin's distance from the face plane, positive inside
        if (h == 0.0 || (inside && h >= r)) continue;
        const double ah = std::abs(h);
        const Vector3d foot = h * f.normal;
        double face = 0.0;
        for (int k = 0; k < f.count; ++k) {
            const Vector3d& a = points_[f.first + k];
            const Vector3d& b = points_[f.first + (k + 1) % f.count];
            Vector3d e = b - a;
            const double len = e.norm();
            if (len == 0.0) continue;
            e /= len;
            const Vector3d q = a + (foot - a).dot(e) * e;  // the foot's projection on the edge's line
            const Vector3d toQ = q - foot;
            const double d = toQ.norm();
            if (d == 0.0) continue;
            const double orientation = toQ.cross(e).dot(f.normal) > 0 ? 1.0 : -1.0;
            const double sa = (q - a).dot(e), sb = (b - q).dot(e);
            auto piece = [&](double s) {
                const double w = ballRightTriangleCone(r, ah, d, std::abs(s));
                const double full = inside ? r * r * r / 3.0 * rightTriangleSolidAngle(ah, d, std::abs(s)) : 0.0;
                return s >= 0 ? w - full : full - w;  // a piece beyond the edge's end counts negative
            };
            face += orientation * (piece(sa) + piece(sb));
        }
        total += h > 0 ? face : -face;
    }
    return total;
}

}  // namespace compacta
