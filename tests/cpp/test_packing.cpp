#include "core/Errors.hpp"
#include "pkg/packing/BallisticDeposition.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

using compacta::BallisticDeposition;
using compacta::Support;

namespace {

BallisticDeposition::Params params(int count, double diameterInRadii, std::uint64_t seed = 1) {
    const double radius = 220e-6;
    return BallisticDeposition::Params{count, diameterInRadii * radius, radius, seed};
}

// Brute force over all pairs: the tests must not share the deposition's grid.
void expectNoOverlapInsideDie(const BallisticDeposition::Params& p, const BallisticDeposition::Result& r) {
    const double R = p.radius, tol = 1e-9 * R, wall = 0.5 * p.dieDiameter - R;
    ASSERT_EQ(static_cast<int>(r.centres.size()), p.count);
    double worst = 0.0;
    for (std::size_t i = 0; i < r.centres.size(); ++i) {
        const Eigen::Vector3d& c = r.centres[i];
        ASSERT_TRUE(c.allFinite()) << "sphere " << i;
        EXPECT_LE(std::hypot(c.x(), c.y()), wall + tol) << "sphere " << i << " outside the die";
        EXPECT_GE(c.z(), R - tol) << "sphere " << i << " below the floor";
        for (std::size_t j = 0; j < i; ++j) worst = std::max(worst, 2 * R - (c - r.centres[j]).norm());
    }
    EXPECT_LE(worst, tol) << "largest overlap " << worst / R << " R";
}

// Every sphere touches the floor, or touches its reported supports (deposited before it, or the die wall)
// and gravity is a non-negative combination of their normals.
void expectEverySphereHeld(const BallisticDeposition::Params& p, const BallisticDeposition::Result& r,
                           std::size_t minimumSupports) {
    const double R = p.radius, tol = 1e-9 * R, wall = 0.5 * p.dieDiameter - R;
    for (std::size_t i = 0; i < r.centres.size(); ++i) {
        const Eigen::Vector3d& c = r.centres[i];
        const auto& supports = r.supports[i];
        if (c.z() - R <= tol) continue;  // on the floor
        ASSERT_GE(supports.size(), minimumSupports) << "sphere " << i << " floats at z = " << c.z() / R << " R";
        ASSERT_LE(supports.size(), 3u);
        Eigen::Matrix3d normals = Eigen::Matrix3d::Zero();
        for (std::size_t k = 0; k < supports.size(); ++k) {
            const Support& s = supports[k];
            ASSERT_NE(s.kind, Support::Kind::Floor) << "sphere " << i << " reports the floor but is above it";
            if (s.kind == Support::Kind::Sphere) {
                ASSERT_LT(s.sphere, static_cast<int>(i)) << "sphere " << i << " rests on a later sphere";
                const Eigen::Vector3d d = c - r.centres[s.sphere];
                EXPECT_NEAR(d.norm(), 2 * R, tol) << "sphere " << i << " does not touch support " << s.sphere;
                normals.col(k) = d.normalized();
            } else {
                const double rp = std::hypot(c.x(), c.y());
                EXPECT_NEAR(rp, wall, tol) << "sphere " << i << " does not touch the die wall";
                normals.col(k) = Eigen::Vector3d(-c.x() / rp, -c.y() / rp, 0.0);
            }
        }
        // Least-squares loads: with 3 independent normals the exact solution; residual checks coplanar pairs.
        const Eigen::MatrixXd used = normals.leftCols(supports.size());
        const Eigen::VectorXd loads = used.colPivHouseholderQr().solve(Eigen::Vector3d::UnitZ());
        EXPECT_LT((used * loads - Eigen::Vector3d::UnitZ()).norm(), 1e-7) << "sphere " << i << " not in equilibrium";
        EXPECT_GE(loads.minCoeff(), -1e-9) << "sphere " << i << " pulls on a support: unstable";
    }
}

TEST(BallisticDeposition, BedHasNoOverlapAndStaysInTheDie) {
    const auto p = params(1500, 24.0);
    const auto r = BallisticDeposition(p).run();
    expectNoOverlapInsideDie(p, r);
    EXPECT_EQ(r.redraws, 0);
}

TEST(BallisticDeposition, EverySphereRestsOnTheFloorOrOnThreeStableSupports) {
    const auto p = params(1500, 24.0, 7);
    const auto r = BallisticDeposition(p).run();
    expectEverySphereHeld(p, r, 3);
    int onFloor = 0, onWall = 0;
    for (std::size_t i = 0; i < r.centres.size(); ++i) {
        onFloor += r.centres[i].z() - p.radius <= 1e-9 * p.radius;
        for (const Support& s : r.supports[i]) onWall += s.kind == Support::Kind::Wall;
    }
    EXPECT_GT(onFloor, 50);  // a full first layer
    EXPECT_GT(onWall, 50);   // the wall does carry spheres
}

TEST(BallisticDeposition, SameSeedGivesTheSameBedBitForBit) {
    const auto p = params(800, 16.0, 42);
    const auto a = BallisticDeposition(p).run();
    const auto b = BallisticDeposition(p).run();
    ASSERT_EQ(a.centres.size(), b.centres.size());
    for (std::size_t i = 0; i < a.centres.size(); ++i)
        for (int d = 0; d < 3; ++d) ASSERT_EQ(a.centres[i][d], b.centres[i][d]) << "sphere " << i;
}

TEST(BallisticDeposition, DifferentSeedsGiveDifferentBeds) {
    const auto a = BallisticDeposition(params(300, 16.0, 1)).run();
    const auto b = BallisticDeposition(params(300, 16.0, 2)).run();
    int same = 0;
    for (std::size_t i = 0; i < a.centres.size(); ++i) same += a.centres[i] == b.centres[i];
    EXPECT_EQ(same, 0);
}

TEST(BallisticDeposition, OneSphereLandsOnTheFloor) {
    const auto p = params(1, 10.0);
    const auto r = BallisticDeposition(p).run();
    ASSERT_EQ(r.centres.size(), 1u);
    EXPECT_DOUBLE_EQ(r.centres[0].z(), p.radius);
    ASSERT_EQ(r.supports[0].size(), 1u);
    EXPECT_EQ(r.supports[0][0].kind, Support::Kind::Floor);
}

// Narrow dies force wall supports and the degenerate two-support rests of a die below 3R: no hang, no
// overlap, every sphere held.
TEST(BallisticDeposition, NarrowDiesStayConsistent) {
    for (double diameter : {2.2, 3.5, 5.0}) {
        SCOPED_TRACE("D = " + std::to_string(diameter) + " R");
        const auto p = params(120, diameter, 3);
        const auto r = BallisticDeposition(p).run();
        expectNoOverlapInsideDie(p, r);
        expectEverySphereHeld(p, r, 2);
        EXPECT_EQ(r.redraws, 0);
    }
}

TEST(BallisticDeposition, BadParametersThrowNamingTheParameter) {
    auto message = [](BallisticDeposition::Params p) -> std::string {
        try {
            BallisticDeposition d(p);
        } catch (const compacta::InputError& e) {
            return e.what();
        }
        return "no error";
    };
    const double nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_NE(message({0, 1e-2, 1e-4, 1}).find("count"), std::string::npos);
    EXPECT_NE(message({-5, 1e-2, 1e-4, 1}).find("count"), std::string::npos);
    EXPECT_NE(message({10, -1e-2, 1e-4, 1}).find("dieDiameter"), std::string::npos);
    EXPECT_NE(message({10, nan, 1e-4, 1}).find("dieDiameter"), std::string::npos);
    EXPECT_NE(message({10, 1e-2, -1e-4, 1}).find("radius"), std::string::npos);
    EXPECT_NE(message({10, 1e-2, 0.0, 1}).find("radius"), std::string::npos);
    EXPECT_NE(message({10, 1e-2, 5e-3, 1}).find("dieDiameter/2"), std::string::npos);  // R = D/2
    EXPECT_EQ(message({10, 1e-2, 4.9e-3, 1}), "no error");
}

}  // namespace
