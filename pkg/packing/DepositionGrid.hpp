#pragma once
#include <Eigen/Core>

#include <vector>

namespace compacta {

// The spheres deposited so far, in units of R, binned in cubic cells of edge 2 (one contact distance)
// so that contact candidates come from the 27 neighbouring cells or a small box: near O(1) per query.
class DepositionGrid {
public:
    explicit DepositionGrid(double wallRadius);  // wallRadius = R_D/R - 1: largest centre distance from the axis

    void add(const Eigen::Vector3d& centre);
    const std::vector<Eigen::Vector3d>& centres() const { return centres_; }
    double wallRadius() const { return wallRadius_; }

    // Appends to `out` the spheres whose centres lie within `reach` of `point`.
    void near(const Eigen::Vector3d& point, double reach, std::vector<int>& out) const;

    // Height at which a centre falling vertically from (x, y, zStart) first touches a sphere or the floor
    // (z = 1). A sphere the vertical line would enter by less than `grazing` is not an obstacle.
    double fallHeight(double x, double y, double zStart, double grazing) const;

private:
    int cellIndex(double coordinate) const;  // x or y -> cell column, clamped to the grid
    int layerIndex(double z) const;
    const std::vector<int>& cell(int ix, int iy, int iz) const {
        return cells_[(static_cast<std::size_t>(iz) * nxy_ + iy) * nxy_ + ix];
    }

    double wallRadius_;
    int nxy_;
    int layers_ = 0;
    std::vector<Eigen::Vector3d> centres_;
    std::vector<std::vector<int>> cells_;  // layer-major, grown a layer at a time as the bed rises
};

}  // namespace compacta
