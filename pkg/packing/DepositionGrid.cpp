#include "pkg/packing/DepositionGrid.hpp"

#include <algorithm>
#include <cmath>

namespace compacta {

namespace {
constexpr double kCell = 2.0;  // one contact distance, in units of R
}

DepositionGrid::DepositionGrid(double wallRadius)
    : wallRadius_(wallRadius), nxy_(static_cast<int>(std::floor(2.0 * wallRadius / kCell)) + 1) {}

int DepositionGrid::cellIndex(double coordinate) const {
    const double k = std::floor((coordinate + wallRadius_) / kCell);
    return static_cast<int>(std::clamp(k, 0.0, static_cast<double>(nxy_ - 1)));
}

int DepositionGrid::layerIndex(double z) const {
    const double k = std::floor(z / kCell);
    return static_cast<int>(std::clamp(k, 0.0, static_cast<double>(std::max(layers_ - 1, 0))));
}

void DepositionGrid::add(const Eigen::Vector3d& centre) {
    const int iz = static_cast<int>(std::max(0.0, std::floor(centre.z() / kCell)));
    if (iz >= layers_) {
        layers_ = iz + 1;
        cells_.resize(static_cast<std::size_t>(layers_) * nxy_ * nxy_);
    }
    const int index = static_cast<int>(centres_.size());
    centres_.push_back(centre);
    cells_[(static_cast<std::size_t>(iz) * nxy_ + cellIndex(centre.y())) * nxy_ + cellIndex(centre.x())]
        .push_back(index);
}

void DepositionGrid::near(const Eigen::Vector3d& point, double reach, std::vector<int>& out) const {
    if (layers_ == 0 || point.z() - reach >= layers_ * kCell) return;
    const double reach2 = reach * reach;
    const int x0 = cellIndex(point.x() - reach), x1 = cellIndex(point.x() + reach);
    const int y0 = cellIndex(point.y() - reach), y1 = cellIndex(point.y() + reach);
    const int z0 = layerIndex(point.z() - reach), z1 = layerIndex(point.z() + reach);
    for (int iz = z0; iz <= z1; ++iz)
        for (int iy = y0; iy <= y1; ++iy)
            for (int ix = x0; ix <= x1; ++ix)
                for (int k : cell(ix, iy, iz))
                    if ((centres_[k] - point).squaredNorm() < reach2) out.push_back(k);
}

double DepositionGrid::fallHeight(double x, double y, double zStart, double grazing) const {
    double best = 1.0;  // the floor
    if (layers_ == 0) return best;
    const int x0 = cellIndex(x - kCell), x1 = cellIndex(x + kCell);
    const int y0 = cellIndex(y - kCell), y1 = cellIndex(y + kCell);
    // One layer above zStart too: a sphere centred there can reach below zStart (round-off contacts).
    const int top = std::isfinite(zStart) ? layerIndex(zStart + kCell) : layers_ - 1;
    const double limit = kCell - grazing;  // a line this far off a centre enters its ball by < grazing
    for (int iz = top; iz >= 0; --iz) {
        // Spheres in this layer and below reach at most (iz + 1) * kCell + kCell.
        if (best >= (iz + 2) * kCell) break;
        for (int iy = y0; iy <= y1; ++iy)
            for (int ix = x0; ix <= x1; ++ix)
                for (int k : cell(ix, iy, iz)) {
                    const Eigen::Vector3d& c = centres_[k];
                    const double h2 = (c.x() - x) * (c.x() - x) + (c.y() - y) * (c.y() - y);
                    if (h2 >= limit * limit) continue;
                    const double half = std::sqrt(kCell * kCell - h2);
                    const double hi = c.z() + half, lo = c.z() - half;
                    // Entering from above at hi; a start already inside the chord is a contact at once.
                    const double hit = hi <= zStart ? hi : (lo < zStart ? zStart : -1.0);
                    best = std::max(best, hit);
                }
    }
    return best;
}

}  // namespace compacta
