#include "core/Wall.hpp"

#include <cmath>

namespace compacta {

namespace {
struct GapVisitor {
    const Eigen::Vector3d& x;
    WallGap operator()(const Plane& p) const { return {(x - p.point).dot(p.normal), p.normal, 0.0}; }
    WallGap operator()(const Cylinder& c) const {
        const Eigen::Vector2d radial = x.head<2>() - c.axis;
        const double rPerp = radial.norm();
        // On the axis every direction is as close; any will do since the gap there is the die radius.
        const Eigen::Vector2d e = rPerp > 0.0 ? Eigen::Vector2d(radial / rPerp) : Eigen::Vector2d::UnitX();
        return {c.radius - rPerp, Eigen::Vector3d(-e.x(), -e.y(), 0.0), rPerp > 0.0 ? 1.0 / rPerp : 0.0};
    }
};
}  // namespace

WallGap wallGap(const Wall& wall, const Eigen::Vector3d& centre) {
    return std::visit(GapVisitor{centre}, wall.shape);
}

}  // namespace compacta
