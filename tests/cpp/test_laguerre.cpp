// Laguerre cells: the ball-in-cell volume against closed forms (caps, whole cells, a centre outside its cell);
// one and two spheres in a die by hand; the tiling of the faceted die on random, crystalline and compacted
// states; the FCC, BCC and HCP cells (volume and face count) and FCC's pores.
#include <gtest/gtest.h>

#include "core/Errors.hpp"
#include "pkg/topology/ConvexCell.hpp"
#include "pkg/topology/LaguerreCells.hpp"

#include <cmath>
#include <map>
#include <random>
#include <vector>

using namespace compacta;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

double ballVolume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }
// The cap of a ball of radius r beyond a plane at distance h < r from its centre.
double cap(double r, double h) { return kPi * (r - h) * (r - h) * (2 * r + h) / 3.0; }

ConvexCell box(const Vector3d& lo, const Vector3d& hi) {
    ConvexCell c;
    const int labels[6] = {0, 1, 2, 3, 4, 5};
    c.resetBox(lo, hi, labels, 1e-12);
    return c;
}

double polygonArea(const LaguerreCells::Die& d) {
    return 0.5 * d.facets * d.radius * d.radius * std::sin(2 * kPi / d.facets);
}

std::vector<Sphere> spheresOf(const std::vector<Vector3d>& centres, double r) {
    std::vector<Sphere> s;
    for (const auto& c : centres) s.push_back({c, r});
    return s;
}

double sum(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s;
}

// The face areas seen from both sides agree, and every face names a real neighbour.
void expectSymmetricFaces(const LaguerreCells& cells) {
    std::map<std::pair<int, int>, double> area;
    const int n = static_cast<int>(cells.volume().size());
    for (int i = 0; i < n; ++i)
        for (int k = cells.faceStart()[i]; k < cells.faceStart()[i + 1]; ++k)
            if (cells.faceLabel()[k] >= 0) area[{i, cells.faceLabel()[k]}] = cells.faceArea()[k];
    for (const auto& [key, a] : area) {
        auto other = area.find({key.second, key.first});
        if (other == area.end()) {
            // a face too small to keep on one side may pass the threshold on the other
            EXPECT_LT(a, 1e-9 * std::pow(cells.volume()[key.first], 2.0 / 3.0)) << key.first << " " << key.second;
            continue;
        }
        EXPECT_NEAR(a, other->second, 1e-9 * a) << key.first << " " << key.second;
    }
}

// Centres of a lattice (basis in units of a) inside a die of radius dieR and height h, at least `margin` from
// the wall and the punches.
std::vector<Vector3d> latticeInDie(const std::vector<Vector3d>& basis, const Vector3d& cellSize, double dieR,
                                   double height, double margin) {
    std::vector<Vector3d> out;
    const int nx = static_cast<int>(dieR / cellSize.x()) + 2, nz = static_cast<int>(height / cellSize.z()) + 2;
    for (int i = -nx; i <= nx; ++i)
        for (int j = -nx; j <= nx; ++j)
            for (int k = 0; k <= nz; ++k)
                for (const auto& b : basis) {
                    const Vector3d p((i + b.x()) * cellSize.x(), (j + b.y()) * cellSize.y(), (k + b.z()) * cellSize.z());
                    if (std::hypot(p.x(), p.y()) < dieR - margin && p.z() > margin && p.z() < height - margin)
                        out.push_back(p);
                }
    return out;
}

struct LatticeCase {
    const char* name;
    std::vector<Vector3d> basis;
    Vector3d cellSize;
    double radius, cellVolume;
    int faces;
};

std::vector<LatticeCase> lattices() {
    const double a = 1.0, d = 1.0;
    const double c = d * std::sqrt(8.0 / 3.0);  // ideal HCP
    return {
        {"fcc", {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}}, {a, a, a}, a / std::sqrt(8.0), a * a * a / 4, 12},
        {"bcc", {{0, 0, 0}, {0.5, 0.5, 0.5}}, {a, a, a}, a * std::sqrt(3.0) / 4, a * a * a / 2, 14},
        // HCP in an orthorhombic cell of four sites: (a, a sqrt 3, c)
        {"hcp",
         {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 1.0 / 6.0, 0.5}, {0, 2.0 / 3.0, 0.5}},
         {d, d * std::sqrt(3.0), c},
         d / 2,
         d * d * d / std::sqrt(2.0),
         12},
    };
}

}  // namespace

TEST(BallInCell, WholeBallAndCaps) {
    const double r = 0.7;
    EXPECT_NEAR(box({-1, -1, -1}, {1, 1, 1}).ballVolume(r), ballVolume(r), 1e-14);
    // cut by one plane at distance 0.3
    auto c = box({-2, -2, -2}, {2, 2, 2});
    c.cut(Vector3d(0, 0, 1), 0.3, 9);
    EXPECT_NEAR(c.ballVolume(r), ballVolume(r) - cap(r, 0.3), 1e-14);
    // cube of half side 0.6: six disjoint caps (0.7 < 0.6 sqrt 2)
    EXPECT_NEAR(box({-0.6, -0.6, -0.6}, {0.6, 0.6, 0.6}).ballVolume(r), ballVolume(r) - 6 * cap(r, 0.6), 1e-14);
    // a ball larger than the cube's half diagonal fills it
    EXPECT_NEAR(box({-0.4, -0.3, -0.2}, {0.3, 0.2, 0.1}).ballVolume(r), 0.7 * 0.5 * 0.3, 1e-14);
    // a tilted plane through the cube corner region: a cap of height r - h
    auto t = box({-2, -2, -2}, {2, 2, 2});
    t.cut(Vector3d(1, 2, 2).normalized(), -0.25, 9);
    EXPECT_NEAR(t.ballVolume(r), cap(r, 0.25), 1e-14);  // the origin is outside: only the far cap is kept
}

TEST(BallInCell, CentreOutsideTheCell) {
    // a slab beyond x = 0.5 holds the cap of height 0.5 of the unit ball
    EXPECT_NEAR(box({0.5, -5, -5}, {5, 5, 5}).ballVolume(1.0), cap(1.0, 0.5), 1e-14);
    // a box the ball covers entirely, away from the centre
    EXPECT_NEAR(box({1, 0, 0}, {2, 1, 1}).ballVolume(10.0), 1.0, 1e-13);
    EXPECT_EQ(box({1, 0, 0}, {2, 1, 1}).ballVolume(0.9), 0.0);
}

TEST(BallInCell, BoxVolumeCentroidArea) {
    auto c = box({-1, -2, 0}, {3, 2, 1});
    EXPECT_NEAR(c.volume(), 16.0, 1e-13);
    EXPECT_NEAR((c.centroid() - Vector3d(1, 0, 0.5)).norm(), 0, 1e-14);
    // the cut leaves a triangular prism x + y <= 1 of the box: corner (3, 2) is cut off
    c.cut(Vector3d(1, 1, 0).normalized(), std::sqrt(0.5) * 3, 7);
    EXPECT_NEAR(c.volume(), 16.0 - 0.5 * 2 * 2, 1e-13);
    double capArea = 0;
    for (const auto& f : c.faces())
        if (f.label == 7) capArea = c.faceArea(f);
    EXPECT_NEAR(capArea, 2 * std::sqrt(2.0), 1e-13);
}

TEST(LaguerreCells, OneSphereFillsTheDie) {
    LaguerreCells::Die die;
    die.radius = 3.0;
    die.lowerZ = 0.0;
    die.upperZ = 4.0;
    die.facets = 64;
    LaguerreCells cells({{Vector3d(0.5, -0.2, 1.0), 1.0}}, die);
    EXPECT_NEAR(cells.volume()[0], polygonArea(die) * 4.0, 1e-12);
    EXPECT_NEAR(cells.dieVolume(), polygonArea(die) * 4.0, 1e-12);
    EXPECT_NEAR(cells.ballVolume()[0], ballVolume(1.0), 1e-13);
    EXPECT_NEAR((cells.centroid()[0] - Vector3d(0, 0, 2)).norm(), 0, 1e-12);
    ASSERT_EQ(cells.faceStart()[1], 3);  // lower and upper punch, die wall
    EXPECT_NEAR(cells.faceArea()[0], 2 * kPi * 3.0 * 4.0 * std::sin(kPi / 64) / (kPi / 64), 1e-10);  // perimeter x h
    EXPECT_EQ(cells.faceLabel()[0], LaguerreCells::kDieWall);
    EXPECT_NEAR(cells.faceArea()[1], polygonArea(die), 1e-12);
}

// A sphere pressed on the lower punch, another on top of it (the pair overlaps), both on the die axis: the
// radical plane, the cells, the shared face and the sphere-in-cell volumes by hand.
TEST(LaguerreCells, TwoSpheresOnThePunch) {
    LaguerreCells::Die die;
    die.radius = 3.0;
    die.lowerZ = 0.0;
    die.upperZ = 5.0;
    const double r1 = 1.0, r2 = 0.8, z1 = 0.9, z2 = 2.4;
    LaguerreCells cells({{Vector3d(0, 0, z1), r1}, {Vector3d(0, 0, z2), r2}}, die);
    // |x - x1|^2 - r1^2 = |x - x2|^2 - r2^2 on the axis
    const double zStar = 0.5 * (z1 + z2) + (r1 * r1 - r2 * r2) / (2 * (z2 - z1));
    const double area = polygonArea(die);
    EXPECT_NEAR(cells.volume()[0], area * zStar, 1e-12);
    EXPECT_NEAR(cells.volume()[1], area * (5.0 - zStar), 1e-12);
    EXPECT_NEAR(cells.volume()[0] + cells.volume()[1], cells.dieVolume(), 1e-12 * cells.dieVolume());
    EXPECT_NEAR(cells.centroid()[0].z(), zStar / 2, 1e-12);
    EXPECT_NEAR(cells.centroid()[1].z(), (zStar + 5.0) / 2, 1e-12);
    // sphere 1 loses the cap beyond the punch and the cap beyond the radical plane (disjoint)
    EXPECT_NEAR(cells.ballVolume()[0], ballVolume(r1) - cap(r1, z1) - cap(r1, zStar - z1), 1e-13);
    EXPECT_NEAR(cells.ballVolume()[1], ballVolume(r2) - cap(r2, z2 - zStar), 1e-13);
    // the shared face is the whole polygon
    int shared = -1;
    for (int k = cells.faceStart()[0]; k < cells.faceStart()[1]; ++k)
        if (cells.faceLabel()[k] == 1) shared = k;
    ASSERT_GE(shared, 0);
    EXPECT_NEAR(cells.faceArea()[shared], area, 1e-12);
}

TEST(LaguerreCells, TilesTheDie) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    LaguerreCells::Die die;
    die.radius = 6.0;
    die.lowerZ = -1.0;
    die.upperZ = 9.0;
    struct Case {
        const char* name;
        std::vector<Sphere> spheres;
    };
    std::vector<Case> cases;
    {  // random polydisperse centres, radii from 0.2 to 0.6
        std::vector<Sphere> s;
        while (s.size() < 3000) {
            const Vector3d p(6 * u(rng), 6 * u(rng), 4 + 5 * u(rng));
            if (std::hypot(p.x(), p.y()) < 5.99) s.push_back({p, 0.4 + 0.2 * u(rng)});
        }
        cases.push_back({"random", s});
    }
    // FCC touching spheres filling the die, degenerate in every octahedral hole
    {
        auto centres = latticeInDie(lattices()[0].basis, {1, 1, 1}, 6.0, 10.0, 0.3);
        for (auto& c : centres) c.z() += die.lowerZ;
        cases.push_back({"fcc", spheresOf(centres, 0.35)});
    }
    {  // compacted: spheres overlapping so their nominal volume is 0.95 of the die
        std::vector<Sphere> s;
        const double n = 3000;
        const double r = std::cbrt(0.95 * polygonArea(die) * 10.0 / n / (4.0 / 3.0 * kPi));
        while (s.size() < n) {
            const Vector3d p(6 * u(rng), 6 * u(rng), 4 + 5 * u(rng));
            if (std::hypot(p.x(), p.y()) < 5.99) s.push_back({p, r * (1 + 0.1 * u(rng))});
        }
        cases.push_back({"compacted", s});
    }
    for (auto& c : cases) {
        LaguerreCells cells(c.spheres, die);
        EXPECT_NEAR(sum(cells.volume()) / cells.dieVolume(), 1.0, 1e-9) << c.name;
        int hidden = 0;
        for (std::size_t i = 0; i < c.spheres.size(); ++i) {
            // a sphere the weights hide (its power cell is empty) has no volume and no faces
            if (cells.hidden()[i]) {
                ++hidden;
                EXPECT_EQ(cells.volume()[i], 0) << c.name << " " << i;
                EXPECT_EQ(cells.faceStart()[i + 1], cells.faceStart()[i]) << c.name << " " << i;
                continue;
            }
            ASSERT_GT(cells.volume()[i], 0) << c.name << " " << i;
            ASSERT_LE(cells.ballVolume()[i], cells.volume()[i] * (1 + 1e-12)) << c.name << " " << i;
            ASSERT_LE(cells.ballVolume()[i], ballVolume(c.spheres[i].radius) * (1 + 1e-12)) << c.name << " " << i;
        }
        EXPECT_LT(hidden, static_cast<int>(c.spheres.size()) / 20) << c.name;  // 56 of 3000 when written
        expectSymmetricFaces(cells);
        EXPECT_GT(cells.poreCentre().size(), c.spheres.size()) << c.name;
    }
}

TEST(LaguerreCells, CrystalCells) {
    for (const auto& lattice : lattices()) {
        LaguerreCells::Die die;
        die.radius = 5.0;
        die.lowerZ = 0.0;
        die.upperZ = 8.0;
        // shifted off the lattice's symmetry axes so no centre sits on a facet's sector boundary
        auto centres = latticeInDie(lattice.basis, lattice.cellSize, 5.0, 8.0, 0.5 * lattice.radius);
        LaguerreCells cells(spheresOf(centres, lattice.radius), die);
        EXPECT_NEAR(sum(cells.volume()) / cells.dieVolume(), 1.0, 1e-9) << lattice.name;
        int interior = 0;
        for (std::size_t i = 0; i < centres.size(); ++i) {
            const auto& p = centres[i];
            if (std::hypot(p.x(), p.y()) > 3.0 || p.z() < 2.0 || p.z() > 6.0) continue;
            ++interior;
            EXPECT_NEAR(cells.volume()[i], lattice.cellVolume, 1e-12) << lattice.name << " " << i;
            EXPECT_EQ(cells.faceStart()[i + 1] - cells.faceStart()[i], lattice.faces) << lattice.name << " " << i;
            EXPECT_NEAR((cells.centroid()[i] - p).norm(), 0, 1e-12) << lattice.name << " " << i;
        }
        EXPECT_GT(interior, 100) << lattice.name;
    }
}

// FCC's pores: the octahedral hole (orthoradius^2 a^2/8, split into four tetrahedra; hole radius (sqrt 2 - 1) R)
// and the tetrahedral one (a^2/16; (sqrt(3/2) - 1) R), nothing else.
TEST(LaguerreCells, FccPores) {
    const auto fcc = lattices()[0];
    LaguerreCells::Die die;
    die.radius = 5.0;
    die.upperZ = 8.0;
    auto centres = latticeInDie(fcc.basis, fcc.cellSize, 5.0, 8.0, 0.5 * fcc.radius);
    LaguerreCells cells(spheresOf(centres, fcc.radius), die);
    int octahedral = 0, tetrahedral = 0;
    for (std::size_t k = 0; k < cells.poreCentre().size(); ++k) {
        const auto& c = cells.poreCentre()[k];
        if (std::hypot(c.x(), c.y()) > 3.0 || c.z() < 2.0 || c.z() > 6.0) continue;
        const double p = cells.porePower()[k], hole = cells.poreHole()[k];
        if (std::abs(p - 1.0 / 8) < 1e-12) {
            ++octahedral;
            EXPECT_NEAR(hole, (std::sqrt(2.0) - 1) * fcc.radius, 1e-12);
        } else if (std::abs(p - 1.0 / 16) < 1e-12) {
            ++tetrahedral;
            EXPECT_NEAR(hole, (std::sqrt(1.5) - 1) * fcc.radius, 1e-12);
        } else {
            ADD_FAILURE() << "pore power " << p;
        }
    }
    EXPECT_GT(tetrahedral, 100);
    EXPECT_GT(octahedral, 100);
}

TEST(LaguerreCells, BadInput) {
    LaguerreCells::Die die;
    die.radius = 2.0;
    die.upperZ = 3.0;
    EXPECT_THROW(LaguerreCells({{Vector3d(0, 0, 1), 0.5}, {Vector3d(0, 0, 1), 0.4}}, die), InputError);
    EXPECT_THROW(LaguerreCells({{Vector3d(2.5, 0, 1), 0.5}}, die), InputError);
    EXPECT_THROW(LaguerreCells({{Vector3d(0, 0, 3.5), 0.5}}, die), InputError);
    EXPECT_THROW(LaguerreCells({{Vector3d(0, 0, 1), -0.5}}, die), InputError);
    EXPECT_THROW(LaguerreCells({{Vector3d(0, NAN, 1), 0.5}}, die), InputError);
    auto flat = die;
    flat.upperZ = 0.0;
    EXPECT_THROW(LaguerreCells({{Vector3d(0, 0, 0), 0.5}}, flat), InputError);
    auto coarse = die;
    coarse.facets = 3;
    EXPECT_THROW(LaguerreCells({{Vector3d(0, 0, 1), 0.5}}, coarse), InputError);
    LaguerreCells none({}, die);
    EXPECT_TRUE(none.volume().empty());
}

// The periodic cell: tiling on random, compacted and crystalline states; one sphere owns the whole cell; the
// FCC cells of a cell of 4 x 4 x 4 unit cells are all exact.
TEST(LaguerreCellsPeriodic, TilesTheCell) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Eigen::Vector3d box(5.0, 6.0, 7.0);
    for (double nominal : {0.3, 0.95}) {
        const int n = 2000;
        const double r = std::cbrt(nominal * box.prod() / n / (4.0 / 3.0 * kPi));
        std::vector<Sphere> s;
        // centres also outside [0, L): they are wrapped
        for (int i = 0; i < n; ++i)
            s.push_back({Vector3d(box.x() * (2 * u(rng) - 0.5), box.y() * u(rng), box.z() * u(rng)),
                         r * (0.9 + 0.2 * u(rng))});
        LaguerreCells cells(s, box);
        EXPECT_NEAR(sum(cells.volume()) / box.prod(), 1.0, 1e-9) << nominal;
        expectSymmetricFaces(cells);
        double ball = 0;
        for (double b : cells.ballVolume()) ball += b;
        EXPECT_LE(ball, box.prod()) << nominal;
        for (const auto& c : cells.poreCentre()) {
            ASSERT_GE(c.minCoeff(), 0.0);
            ASSERT_TRUE(c.x() < box.x() && c.y() < box.y() && c.z() < box.z());
        }
    }
}

TEST(LaguerreCellsPeriodic, OneSphereAndFcc) {
    const Eigen::Vector3d box(2.0, 3.0, 4.0);
    LaguerreCells one({{Vector3d(0.3, -1.0, 9.0), 0.5}}, box);
    EXPECT_NEAR(one.volume()[0], 24.0, 1e-12);
    EXPECT_NEAR(one.ballVolume()[0], ballVolume(0.5), 1e-13);

    const auto fcc = lattices()[0];
    std::vector<Vector3d> centres;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k)
                for (const auto& b : fcc.basis) centres.push_back(Vector3d(i, j, k) + b + Vector3d(0.1, 0.2, 0.3));
    LaguerreCells cells(spheresOf(centres, fcc.radius), Eigen::Vector3d(4, 4, 4));
    for (std::size_t i = 0; i < centres.size(); ++i) {
        EXPECT_NEAR(cells.volume()[i], fcc.cellVolume, 1e-12) << i;
        EXPECT_EQ(cells.faceStart()[i + 1] - cells.faceStart()[i], fcc.faces) << i;
    }
    int tetrahedral = 0, octahedral = 0;
    for (double p : cells.porePower()) {
        if (std::abs(p - 1.0 / 16) < 1e-12) ++tetrahedral;
        if (std::abs(p - 1.0 / 8) < 1e-12) ++octahedral;
    }
    EXPECT_EQ(tetrahedral, 2 * 256);               // two tetrahedral holes per sphere
    EXPECT_EQ(tetrahedral + octahedral, static_cast<int>(cells.porePower().size()));
    EXPECT_THROW(LaguerreCells({{Vector3d(0, 0, 0), 0.5}}, Eigen::Vector3d(1, 0, 1)), InputError);
    EXPECT_THROW(LaguerreCells({{Vector3d(0, 0, 0), 0.5}, {Vector3d(2, 0, 0), 0.5}}, Eigen::Vector3d(2, 2, 2)),
                 InputError);  // the same centre once wrapped
}
