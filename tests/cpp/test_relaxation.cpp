// NewtonRelaxation and EnergyModel against closed forms (SPEC 3): spheres between punches for both
// laws at m = 1, 2, 5, 17, a chain of n spheres, a simple cubic crystal in a box of six planes; energy,
// gradient and Hessian consistent by finite differences; the residual criterion; the errors.
#include <gtest/gtest.h>

#include "ClosedForms.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/relax/EnergyModel.hpp"
#include "pkg/relax/FireRelaxation.hpp"
#include "pkg/relax/LbfgsRelaxation.hpp"
#include "pkg/relax/NewtonRelaxation.hpp"
#include "pkg/relax/Threads.hpp"
#include "pkg/topology/NeighbourCollider.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <set>
#include <string>
#include <utility>
#include <vector>

using namespace compacta;

namespace {

constexpr double R = 1.0 / 4096.0;  // ~244 um, exact in binary: lattice coordinates are exact

struct LawCase {
    std::string name;
    ContactLaw law;
};

std::vector<LawCase> laws() {
    return {{"hertz", HertzElastic({10e9, 0.3})},
            {"storakers_m1", StorakersPlastic({245e9, 1.0})},
            {"storakers_m2", StorakersPlastic({245e9, 2.0})},
            {"storakers_m5", StorakersPlastic({245e9, 5.0})},
            {"storakers_m17", StorakersPlastic({245e9, 17.0})}};
}

Wall lowerPunch(double z = 0.0) { return {"lower_punch", Plane{Eigen::Vector3d(0, 0, z), Eigen::Vector3d::UnitZ()}}; }
Wall upperPunch(double z) { return {"upper_punch", Plane{Eigen::Vector3d(0, 0, z), -Eigen::Vector3d::UnitZ()}}; }

struct Rig {
    Scene scene;
    std::shared_ptr<NeighbourCollider> collider;
    std::shared_ptr<NewtonRelaxation> relax;
};

Rig makeRig(const ContactLaw& law, std::vector<Sphere> spheres, std::vector<Wall> walls,
            NewtonRelaxation::Params p = {}, bool dieCurvature = false) {
    Rig r;
    r.scene.spheres = std::move(spheres);
    r.scene.walls = std::move(walls);
    r.scene.contactModel = ContactModel{law, dieCurvature};
    r.collider = std::make_shared<NeighbourCollider>(NeighbourCollider::Params{});
    r.relax = std::make_shared<NewtonRelaxation>(p, "relax");
    r.scene.engines = {r.collider, r.relax};
    return r;
}

// gamma with law.force(gamma) = f; the bracket starts at a micro-overlap of this test's radius.
double invert(const PowerLaw& law, double f) { return closed_form::invert(law, f, 1e-6 * R); }
using closed_form::relErr;
using closed_form::solveForce;

// Net force on every particle from the scene's contact lists, recomputed here: max |sum| / mean force.
double independentResidual(const Scene& s, double forceThreshold) {
    std::vector<Eigen::Vector3d> net(s.spheres.size(), Eigen::Vector3d::Zero());
    double sum = 0.0;
    int count = 0;
    for (const PairContact& c : s.pairContacts) {
        net[c.i] -= c.force * c.normal;
        net[c.j] += c.force * c.normal;
        if (c.overlap / (s.spheres[c.i].radius + s.spheres[c.j].radius) > forceThreshold) sum += c.force, ++count;
    }
    for (const WallContact& c : s.wallContacts) {
        net[c.particle] += c.force * c.normal;
        if (c.delta / s.spheres[c.particle].radius > forceThreshold) sum += c.force, ++count;
    }
    double worst = 0.0;
    for (const auto& v : net) worst = std::max(worst, v.norm());
    return count ? worst / (sum / count) : 0.0;
}

class RelaxationLaw : public ::testing::TestWithParam<LawCase> {};

// gtest prints a parameter in every test's description (ctest -N shows it): its name, not its bytes.
void PrintTo(const LawCase& c, std::ostream* os) { *os << c.name; }

}  // namespace

// Two spheres of unequal radii on the axis between two punches, no die. Equilibrium: the three contacts
// carry one force f with delta_1(f) + gamma(f) + delta_2(f) = 2 R_1 + 2 R_2 - H, each from its own law
// (walls through the mirror convention, gamma_w = 2 delta).
TEST_P(RelaxationLaw, TwoSpheresBetweenTwoPunches) {
    const double r1 = R, r2 = 0.7 * R, squeeze = 3e-3 * R;
    const double H = 2.0 * r1 + 2.0 * r2 - squeeze;
    Rig rig = makeRig(GetParam().law, {{Eigen::Vector3d(0, 0, r1), r1}, {Eigen::Vector3d(0, 0, 2 * r1 + r2), r2}},
                      {lowerPunch(), upperPunch(H)});
    rig.scene.run(1);
    ASSERT_TRUE(rig.scene.relaxation.converged);
    EXPECT_LE(rig.scene.relaxation.residual, rig.relax->params().tol);

    const ContactModel& model = contactModelOf(rig.scene);
    const PowerLaw pair = model.pair(r1, r2), w1 = model.wall(r1, rig.scene.walls[0]), w2 = model.wall(r2, rig.scene.walls[1]);
    const double f = solveForce(
        [&](double force) { return 0.5 * invert(w1, force) + invert(pair, force) + 0.5 * invert(w2, force); }, squeeze);
    const double gamma = invert(pair, f);

    ASSERT_EQ(rig.scene.pairContacts.size(), 1u);
    ASSERT_EQ(rig.scene.wallContacts.size(), 2u);
    EXPECT_LT(relErr(rig.scene.pairContacts[0].force, f), 1e-7);
    EXPECT_LT(relErr(rig.scene.pairContacts[0].overlap, gamma), 1e-7);
    for (const WallContact& c : rig.scene.wallContacts) {
        EXPECT_LT(relErr(c.force, f), 1e-7) << "wall " << c.wall;
        const PowerLaw& w = c.wall == 0 ? w1 : w2;
        EXPECT_LT(relErr(c.delta, 0.5 * invert(w, f)), 1e-7);
    }
    // Nothing moved sideways.
    for (const Sphere& s : rig.scene.spheres) EXPECT_EQ(s.position.head<2>().norm(), 0.0);
}

// A chain of n identical spheres between two punches: every contact carries the same force, the pair
// overlap is gamma = (2Rn - H)/n and the wall deformation delta = gamma/2 (F(gamma) = F_w(2 delta)).
// A free sphere off the chain (a rattler with an empty Hessian row) must not disturb the solve.
TEST_P(RelaxationLaw, ChainOfNSpheresBetweenTwoPunches) {
    // Tiny (just above the force threshold), moderate and large squeezes (the punch starts 0.4 R deep).
    for (const auto& [n, gammaOverR] : std::vector<std::pair<int, double>>{
             {2, 2e-3}, {5, 2e-3}, {12, 2e-3}, {5, 4e-5}, {5, 0.08}}) {
        const double gamma = gammaOverR * R;
        const double H = 2.0 * R * n - n * gamma;
        std::vector<Sphere> s;
        for (int k = 0; k < n; ++k) s.push_back({Eigen::Vector3d(0, 0, R + 2.0 * R * k), R});
        s.push_back({Eigen::Vector3d(6.0 * R, 0.0, 0.5 * H), R});  // rattler
        Rig rig = makeRig(GetParam().law, s, {lowerPunch(), upperPunch(H)});
        rig.scene.run(1);
        ASSERT_TRUE(rig.scene.relaxation.converged) << "n = " << n;
        EXPECT_TRUE(rig.scene.relaxation.jammed) << "gamma/R = " << gammaOverR;
        EXPECT_LE(rig.scene.relaxation.residual, rig.relax->params().tol);
        const PowerLaw law = contactModelOf(rig.scene).pair(R, R);
        const double f = law.force(gamma);
        ASSERT_EQ(rig.scene.pairContacts.size(), static_cast<std::size_t>(n - 1)) << "n = " << n;
        ASSERT_EQ(rig.scene.wallContacts.size(), 2u);
        for (const PairContact& c : rig.scene.pairContacts) {
            EXPECT_LT(relErr(c.overlap, gamma), 1e-6) << "n = " << n << ", gamma/R = " << gammaOverR << ", pair " << c.i
                                                      << "-" << c.j;
            EXPECT_LT(relErr(c.force, f), 1e-6);
        }
        for (const WallContact& c : rig.scene.wallContacts) {
            EXPECT_LT(relErr(2.0 * c.delta, gamma), 1e-6) << "n = " << n << " wall " << c.wall;
            EXPECT_LT(relErr(c.force, f), 1e-6);
        }
        EXPECT_EQ(rig.scene.spheres[n].position, Eigen::Vector3d(6.0 * R, 0.0, 0.5 * H));  // the rattler stays
        EXPECT_LE(independentResidual(rig.scene, rig.relax->params().forceThreshold), 1e-8);
    }
}

// A sphere pressed between the punches: delta = (2R - H)/2 on each, force F(2R - H) of the pair law.
TEST_P(RelaxationLaw, SphereOnAPunch) {
    const double squeeze = 4e-3 * R;
    // Start off-centre in z: the solve must move it to the middle.
    Rig rig = makeRig(GetParam().law, {{Eigen::Vector3d(0, 0, R - 0.3 * squeeze), R}},
                      {lowerPunch(), upperPunch(2.0 * R - squeeze)});
    rig.scene.run(1);
    ASSERT_TRUE(rig.scene.relaxation.converged);
    const double f = contactModelOf(rig.scene).pair(R, R).force(squeeze);
    ASSERT_EQ(rig.scene.wallContacts.size(), 2u);
    for (const WallContact& c : rig.scene.wallContacts) {
        EXPECT_LT(relErr(c.delta, 0.5 * squeeze), 1e-7);
        EXPECT_LT(relErr(c.force, f), 1e-7);
    }
    EXPECT_TRUE(rig.scene.pairContacts.empty());
    EXPECT_TRUE(rig.scene.relaxation.jammed);
}

// A sphere pressed between the die wall and a vertical plane, with the die-curvature option: the die law
// uses R_e = R sqrt(R_D/(R_D - R)), the plane the flat law; the two forces balance.
TEST_P(RelaxationLaw, SphereBetweenCurvedDieAndPlane) {
    const double rD = 10.0 * R, squeeze = 3e-3 * R;
    for (bool curved : {false, true}) {
        // Plane x = rD - 2R + squeeze, normal +x: delta_plane + delta_die = squeeze on the x axis.
        const Wall die{"die", Cylinder{{0.0, 0.0}, rD}};
        const Wall side{"side", Plane{Eigen::Vector3d(rD - 2.0 * R + squeeze, 0, 0), Eigen::Vector3d::UnitX()}};
        Rig rig = makeRig(GetParam().law, {{Eigen::Vector3d(rD - R, 0, 0), R}}, {die, side}, {}, curved);
        rig.scene.run(1);
        ASSERT_TRUE(rig.scene.relaxation.converged);
        const ContactModel& model = contactModelOf(rig.scene);
        const PowerLaw wd = model.wall(R, die), wp = model.wall(R, side);
        const double f = solveForce([&](double force) { return 0.5 * invert(wd, force) + 0.5 * invert(wp, force); },
                                    squeeze);
        ASSERT_EQ(rig.scene.wallContacts.size(), 2u);
        for (const WallContact& c : rig.scene.wallContacts) {
            EXPECT_LT(relErr(c.force, f), 1e-7) << (curved ? "curved" : "flat");
            EXPECT_LT(relErr(c.delta, 0.5 * invert(c.wall == 0 ? wd : wp, f)), 1e-7);
        }
        if (curved) {
            EXPECT_LT(rig.scene.wallContacts[0].delta, 0.5 * squeeze);  // the stiffer die yields less
        } else {
            EXPECT_LT(relErr(rig.scene.wallContacts[0].delta, 0.5 * squeeze), 1e-7);
        }
    }
}

// A simple cubic crystal in a box of six planes (touching, maximally degenerate triangulation input),
// compressed along z: every vertical contact carries the chain force, no lateral force appears.
TEST_P(RelaxationLaw, SimpleCubicCrystalInABoxCompressedAlongZ) {
    const int nx = 4, ny = 3, nz = 6;
    const double gamma = 2e-3 * R, H = 2.0 * R * nz - nz * gamma;
    std::vector<Sphere> s;
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j)
            for (int k = 0; k < nz; ++k) s.push_back({Eigen::Vector3d(R + 2 * R * i, R + 2 * R * j, R + 2 * R * k), R});
    std::vector<Wall> box{lowerPunch(), upperPunch(H),
                          {"x_low", Plane{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()}},
                          {"x_high", Plane{Eigen::Vector3d(2 * R * nx, 0, 0), -Eigen::Vector3d::UnitX()}},
                          {"y_low", Plane{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY()}},
                          {"y_high", Plane{Eigen::Vector3d(0, 2 * R * ny, 0), -Eigen::Vector3d::UnitY()}}};
    Rig rig = makeRig(GetParam().law, s, box);
    rig.scene.run(1);
    ASSERT_TRUE(rig.scene.relaxation.converged);
    const double tol = rig.relax->params().tol;
    EXPECT_LE(rig.scene.relaxation.residual, tol);
    const double f = contactModelOf(rig.scene).pair(R, R).force(gamma);

    int vertical = 0;
    double lateralMax = 0.0;
    for (const PairContact& c : rig.scene.pairContacts) {
        if (std::abs(c.normal.z()) > 0.5) {
            ++vertical;
            EXPECT_LT(relErr(c.force, f), 1e-6) << c.i << "-" << c.j;
        } else {
            lateralMax = std::max(lateralMax, c.force);
        }
    }
    EXPECT_EQ(vertical, nx * ny * (nz - 1));
    int punch = 0;
    for (const WallContact& c : rig.scene.wallContacts) {
        if (c.wall < 2) {
            ++punch;
            EXPECT_LT(relErr(c.force, f), 1e-6);
            EXPECT_LT(relErr(2.0 * c.delta, gamma), 1e-6);
        } else {
            lateralMax = std::max(lateralMax, c.force);
        }
    }
    EXPECT_EQ(punch, 2 * nx * ny);
    EXPECT_LE(lateralMax, tol * f);
    for (std::size_t p = 0; p < s.size(); ++p)
        EXPECT_LE((rig.scene.spheres[p].position.head<2>() - s[p].position.head<2>()).norm(), 1e-12 * R);
}

INSTANTIATE_TEST_SUITE_P(Laws, RelaxationLaw, ::testing::ValuesIn(laws()),
                         [](const ::testing::TestParamInfo<LawCase>& info) { return info.param.name; });

// ---- EnergyModel: gradient and Hessian against finite differences ---------------------------------

namespace {

// A random overlapping bed in a die of radius 3R between punches at 0 and 7R, with every candidate overlap
// kept away from zero (F'' diverges at gamma -> 0 for p < 2, which would spoil the differences, not the code).
// Radii spread over 0.8-1.2 R, or all R: EnergyModel has a vectorized path for one pair law (equal radii).
Scene randomOverlappingDieBed(const ContactLaw& law, bool dieCurvature, unsigned seed, bool equalRadii) {
    Scene scene;
    const double rD = 3.0 * R, H = 7.0 * R;
    scene.walls = {lowerPunch(), upperPunch(H), {"die", Cylinder{{0.0, 0.0}, rD}}};
    scene.contactModel = ContactModel{law, dieCurvature};
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    auto farFromOnset = [&](const Scene& sc, std::size_t last) {
        const Sphere& a = sc.spheres[last];
        for (std::size_t q = 0; q < last; ++q) {
            const Sphere& b = sc.spheres[q];
            const double gap = std::abs((a.position - b.position).norm() - a.radius - b.radius);
            if (gap < 2e-2 * R) return false;
            if ((a.position - b.position).norm() < 0.8 * (a.radius + b.radius)) return false;  // overlaps < 0.2 (R_i + R_j)
        }
        for (const Wall& w : sc.walls)
            if (std::abs(wallGap(w, a.position).gap - a.radius) < 2e-2 * R) return false;
        return true;
    };
    // Random sequential placement under these exclusions fills up sooner with equal radii: fewer spheres.
    const std::size_t count = equalRadii ? 26 : 30;
    for (long attempt = 0; scene.spheres.size() < count; ++attempt) {
        if (attempt > 1000000) throw std::runtime_error("randomOverlappingDieBed: cannot place the spheres");
        const double spread = u(rng);
        const double r = equalRadii ? R : R * (0.8 + 0.4 * spread);
        const double rho = (rD - 0.8 * r) * std::sqrt(u(rng)), t = 2 * M_PI * u(rng);
        scene.spheres.push_back({Eigen::Vector3d(rho * std::cos(t), rho * std::sin(t), 0.8 * r + (H - 1.6 * r) * u(rng)), r});
        if (!farFromOnset(scene, scene.spheres.size() - 1)) scene.spheres.pop_back();
    }
    return scene;
}

struct FdCase {
    std::string name;
    ContactLaw law;
    bool dieCurvature;
    bool equalRadii = false;
};

class EnergyFiniteDifferences : public ::testing::TestWithParam<FdCase> {};

void PrintTo(const FdCase& c, std::ostream* os) { *os << c.name; }

}  // namespace

TEST_P(EnergyFiniteDifferences, GradientAndHessian) {
    Scene scene = randomOverlappingDieBed(GetParam().law, GetParam().dieCurvature, 21, GetParam().equalRadii);
    NeighbourCollider collider({0.5 * R});
    collider.refresh(scene);
    EnergyModel model(5e-6);
    model.bind(scene, contactModelOf(scene));

    // The configuration has what the test is about: pair overlaps and contacts on each of the three walls.
    evaluateContacts(scene);
    ASSERT_GT(scene.pairContacts.size(), 10u);
    std::set<int> walls;
    for (const auto& c : scene.wallContacts) walls.insert(c.wall);
    ASSERT_EQ(walls.size(), 3u);

    Eigen::VectorXd g, gp, gm;
    const EnergyModel::Evaluation ev = model.evaluate(scene, g);
    EXPECT_NEAR(ev.energy, model.energy(scene), 1e-14 * ev.energy);
    // The residual is minus the gradient: compare with the contact lists' net forces.
    for (std::size_t p = 0; p < scene.spheres.size(); ++p) {
        Eigen::Vector3d net = Eigen::Vector3d::Zero();
        for (const auto& c : scene.pairContacts) {
            if (c.i == int(p)) net -= c.force * c.normal;
            if (c.j == int(p)) net += c.force * c.normal;
        }
        for (const auto& c : scene.wallContacts)
            if (c.particle == int(p)) net += c.force * c.normal;
        const double unit = model.forceUnit();  // [N] per unit of the gradient
        EXPECT_LE((net + unit * g.segment<3>(3 * p)).norm(), 1e-12 * unit * g.cwiseAbs().maxCoeff()) << "particle " << p;
    }
    // Energy of the walls: W(2 delta)/2 (mirror convention), pairs W(gamma).
    double expected = 0.0;
    const ContactModel& cm = contactModelOf(scene);
    for (const auto& c : scene.pairContacts)
        expected += cm.pair(scene.spheres[c.i].radius, scene.spheres[c.j].radius).energy(c.overlap);
    for (const auto& c : scene.wallContacts)
        expected += 0.5 * cm.wall(scene.spheres[c.particle].radius, scene.walls[c.wall]).energy(2.0 * c.delta);
    EXPECT_LT(relErr(ev.energy * model.forceUnit(), expected), 1e-12);

    model.assembleHessian(scene, false);
    const int n = 3 * static_cast<int>(scene.spheres.size());
    const Eigen::MatrixXd hessian = model.hessian().selfadjointView<Eigen::Lower>() * Eigen::MatrixXd::Identity(n, n);
    model.assembleHessian(scene, true);
    const Eigen::MatrixXd psd = model.hessian().selfadjointView<Eigen::Lower>() * Eigen::MatrixXd::Identity(n, n);

    const double h = 1e-7 * R;
    const double gScale = g.cwiseAbs().maxCoeff(), hScale = hessian.cwiseAbs().maxCoeff();
    double worstG = 0.0, worstH = 0.0;
    for (int q = 0; q < n; ++q) {
        double& x = scene.spheres[q / 3].position[q % 3];
        const double x0 = x;
        x = x0 + h;
        const double ep = model.energy(scene);
        model.evaluate(scene, gp);
        x = x0 - h;
        const double em = model.energy(scene);
        model.evaluate(scene, gm);
        x = x0;
        worstG = std::max(worstG, std::abs((ep - em) / (2 * h) - g[q]));
        worstH = std::max(worstH, ((gp - gm) / (2 * h) - hessian.col(q)).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worstG, 1e-6 * gScale) << "gradient vs energy differences";
    EXPECT_LE(worstH, 1e-5 * hScale) << "Hessian vs gradient differences";
    // The geometric term is what makes the full Hessian indefinite; without it the model is PSD.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(psd);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12 * hScale);
    EXPECT_GT((hessian - psd).norm(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Laws, EnergyFiniteDifferences,
                         ::testing::Values(FdCase{"hertz", HertzElastic({10e9, 0.3}), false},
                                           FdCase{"storakers_m1", StorakersPlastic({245e9, 1.0}), false},
                                           FdCase{"storakers_m5", StorakersPlastic({245e9, 5.0}), false},
                                           FdCase{"storakers_m17", StorakersPlastic({245e9, 17.0}), false},
                                           FdCase{"hertz_curved_die", HertzElastic({10e9, 0.3}), true},
                                           FdCase{"storakers_m5_curved_die", StorakersPlastic({245e9, 5.0}), true},
                                           FdCase{"hertz_equal_radii", HertzElastic({10e9, 0.3}), false, true},
                                           FdCase{"storakers_m5_equal_radii", StorakersPlastic({245e9, 5.0}), false, true},
                                           FdCase{"storakers_m17_equal_radii_curved_die", StorakersPlastic({245e9, 17.0}), true, true}),
                         [](const ::testing::TestParamInfo<FdCase>& info) { return info.param.name; });

// ---- convergence criterion and errors -------------------------------------------------------------

namespace {
Rig squeezedCrystal(NewtonRelaxation::Params p, double squeezeFraction = 2e-3) {
    std::vector<Sphere> s;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 4; ++k) s.push_back({Eigen::Vector3d(R + 2 * R * i, R + 2 * R * j, R + 2 * R * k), R});
    const double H = 8.0 * R * (1.0 - squeezeFraction);
    return makeRig(StorakersPlastic({245e9, 5.0}), s,
                   {lowerPunch(), upperPunch(H), {"die", Cylinder{{3 * R, 3 * R}, 3.0 * std::sqrt(2.0) * R + 0.2 * R}}}, p);
}
}  // namespace

TEST(Relaxation, ReachesTheResidualCriterion) {
    for (double tol : {1e-6, 1e-9, 1e-11}) {
        NewtonRelaxation::Params p;
        p.tol = tol;
        Rig rig = squeezedCrystal(p);
        rig.scene.run(1);
        const RelaxationStats& st = rig.scene.relaxation;
        ASSERT_TRUE(st.converged);
        EXPECT_TRUE(st.jammed);
        EXPECT_LE(st.residual, tol);
        EXPECT_GT(st.meanForce, 0.0);
        EXPECT_GE(st.iterations, 1);
        // Recomputed from the contact lists, not from the solver's own bookkeeping.
        EXPECT_LE(independentResidual(rig.scene, p.forceThreshold), 1.01 * tol);
        EXPECT_EQ(rig.scene.contactsStep, 0);
    }
}

TEST(Relaxation, ConvergenceErrorNamesTheStep) {
    NewtonRelaxation::Params p;
    p.maxIterations = 1;
    Rig rig = squeezedCrystal(p, 2e-2);
    auto relax = rig.scene.engines;
    rig.scene.engines.clear();
    rig.scene.run(3);  // the failing step is step 3
    rig.scene.engines = relax;
    try {
        rig.scene.run(1);
        FAIL() << "a 1-iteration solve of a 2 % squeeze converged";
    } catch (const ConvergenceError& e) {
        EXPECT_EQ(e.step(), 3);
        EXPECT_TRUE(std::isfinite(e.residual()));
        EXPECT_GT(e.residual(), p.tol);
        const std::string what = e.what();
        EXPECT_NE(what.find("step 3"), std::string::npos) << what;
        EXPECT_NE(what.find("residual"), std::string::npos) << what;
    }
    EXPECT_FALSE(rig.scene.relaxation.converged);  // the failed solve recorded nothing as converged
    EXPECT_EQ(rig.scene.step(), 3);
}

TEST(Relaxation, AnInterruptStopsTheSolveAndTheSceneRefusesToGoOn) {
    // The Python binding's poll raises KeyboardInterrupt; here a poll that throws stands in for it.
    Rig rig = squeezedCrystal({}, 2e-2);
    int polls = 0;
    rig.scene.interruptPoll = [&] {
        ++polls;
        throw std::runtime_error("interrupted");
    };
    EXPECT_THROW(rig.scene.run(1), std::runtime_error);
    EXPECT_EQ(polls, 1);
    EXPECT_TRUE(rig.scene.interrupted());
    EXPECT_EQ(rig.scene.step(), 0);
    EXPECT_FALSE(rig.scene.relaxation.converged);
    rig.scene.interruptPoll = nullptr;
    try {
        rig.scene.run(1);
        FAIL() << "an interrupted scene ran another step";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("interrupt stopped step 0"), std::string::npos) << e.what();
    }
    // A poll that does not throw changes nothing.
    Rig quiet = squeezedCrystal({}, 2e-2);
    Rig reference = squeezedCrystal({}, 2e-2);
    polls = 0;
    quiet.scene.interruptPoll = [&] { ++polls; };
    quiet.scene.run(1);
    reference.scene.run(1);
    EXPECT_GE(polls, 1);
    ASSERT_TRUE(quiet.scene.relaxation.converged);
    for (std::size_t i = 0; i < quiet.scene.spheres.size(); ++i)
        EXPECT_EQ(quiet.scene.spheres[i].position, reference.scene.spheres[i].position);
}

TEST(Relaxation, InputErrors) {
    // No collider in the list.
    {
        Rig rig = squeezedCrystal({});
        rig.scene.engines = {rig.relax};
        EXPECT_THROW(rig.scene.run(1), InputError);
    }
    // No contact law.
    {
        Rig rig = squeezedCrystal({});
        rig.scene.contactModel.reset();
        EXPECT_THROW(rig.scene.run(1), InputError);
    }
    // Bad parameters.
    auto bad = [](auto edit) {
        NewtonRelaxation::Params p;
        edit(p);
        EXPECT_THROW(NewtonRelaxation(p, ""), InputError);
    };
    bad([](auto& p) { p.tol = 0.0; });
    bad([](auto& p) { p.tol = 1.0; });
    bad([](auto& p) { p.tol = std::nan(""); });
    bad([](auto& p) { p.maxIterations = 0; });
    bad([](auto& p) { p.forceThreshold = 0.0; });
    bad([](auto& p) { p.maxStep = 0.0; });
    bad([](auto& p) { p.maxStep = 2.0; });
    bad([](auto& p) { p.minShift = 0.0; });
    bad([](auto& p) { p.linearSolver = "lu"; });
}

TEST(Relaxation, SceneWithoutWallsComputesNoWallContacts) {
    // Overlapping spheres and no walls: they are pushed apart until no overlap carries force.
    std::vector<Sphere> s;
    for (int k = 0; k < 5; ++k) s.push_back({Eigen::Vector3d(1.9 * R * k, 0.01 * R * k, 0), R});
    Rig rig = makeRig(StorakersPlastic({245e9, 5.0}), s, {});
    rig.scene.run(1);
    ASSERT_TRUE(rig.scene.relaxation.converged);
    EXPECT_FALSE(rig.scene.relaxation.jammed);
    EXPECT_TRUE(rig.scene.wallCandidates.empty());
    EXPECT_TRUE(rig.scene.wallContacts.empty());
    for (const PairContact& c : rig.scene.pairContacts) EXPECT_LE(c.overlap / (2 * R), 5e-6);
}

TEST(Relaxation, EmptyDieSingleParticleAndWallOnlyContacts) {
    const ContactLaw law = StorakersPlastic({245e9, 17.0});
    const Wall die{"die", Cylinder{{0.0, 0.0}, 4.0 * R}};
    // An empty die.
    Rig empty = makeRig(law, {}, {lowerPunch(), upperPunch(2 * R), die});
    EXPECT_NO_THROW(empty.scene.run(2));
    EXPECT_TRUE(empty.scene.relaxation.converged);
    EXPECT_FALSE(empty.scene.relaxation.jammed);
    // A single free particle: nothing to do, nothing moves.
    const Eigen::Vector3d centre(0.5 * R, -R, 3 * R);
    Rig one = makeRig(law, {{centre, R}}, {lowerPunch(), upperPunch(6 * R), die});
    one.scene.run(1);
    EXPECT_TRUE(one.scene.relaxation.converged);
    EXPECT_EQ(one.scene.spheres[0].position, centre);
    // A particle pressed into the die wall only, off the axis: pushed back until it no longer carries force.
    Rig wall = makeRig(law, {{Eigen::Vector3d(3.1 * R, 0, 3 * R), R}}, {lowerPunch(), upperPunch(6 * R), die});
    wall.scene.run(1);
    ASSERT_TRUE(wall.scene.relaxation.converged);
    EXPECT_FALSE(wall.scene.relaxation.jammed);
    const double r = wall.scene.spheres[0].position.head<2>().norm();
    EXPECT_LE(r + R - 4.0 * R, 5e-6 * R);
    EXPECT_TRUE(wall.scene.spheres[0].position.allFinite());
}

// Stands in for a loading engine: sets the step's contact resolution, as PunchController does from its increment.
class ContactResolution final : public Engine {
public:
    explicit ContactResolution(double resolution) : resolution_(resolution) {}
    void run(Scene& scene) override { scene.contactResolution = resolution_; }
    const char* typeName() const override { return "ContactResolution"; }
private:
    double resolution_;
};

// A column of two spheres squeezed between the punches by 2e-6 of a diameter is jammed: every solver balances
// it. With a contact resolution above its overlaps (a punch step of 1e-3 resolves overlaps to 5e-5 of 2R) the
// same state counts as unjammed as it is, since what it carries is below what the step can resolve.
TEST(Relaxation, AStateWhoseOverlapsLieBelowTheContactResolutionIsUnjammed) {
    const double squeeze = 4e-6 * R;
    const std::vector<Sphere> column = {{Eigen::Vector3d(0, 0, R), R}, {Eigen::Vector3d(0, 0, 3 * R), R}};
    auto solvers = [] {
        return std::vector<std::shared_ptr<Engine>>{std::make_shared<NewtonRelaxation>(NewtonRelaxation::Params{}),
                                                    std::make_shared<FireRelaxation>(FireRelaxation::Params{}),
                                                    std::make_shared<LbfgsRelaxation>(LbfgsRelaxation::Params{})};
    };
    for (double resolution : {0.0, 5e-5}) {
        for (const auto& solver : solvers()) {
            Scene scene;
            scene.spheres = column;
            scene.walls = {lowerPunch(), upperPunch(4 * R - squeeze)};
            scene.contactModel = ContactModel{StorakersPlastic({245e9, 1.0}), false};
            scene.engines = {std::make_shared<ContactResolution>(resolution),
                             std::make_shared<NeighbourCollider>(NeighbourCollider::Params{}), solver};
            scene.run(1);
            const RelaxationStats& st = scene.relaxation;
            ASSERT_TRUE(st.converged) << solver->typeName();
            EXPECT_EQ(st.jammed, resolution == 0.0) << solver->typeName();
            if (resolution > 0.0) {
                EXPECT_EQ(st.iterations, 0) << solver->typeName();
                EXPECT_LE(st.residual, resolution);  // the largest overlap gamma/(2R)
                EXPECT_GT(st.meanForce, 0.0);  // over the contacts above the force threshold, as for a jammed one
            } else {
                EXPECT_LE(independentResidual(scene, 1e-9), 1.01 * kDefaultTolerance) << solver->typeName();
            }
        }
    }
}

// The threaded evaluation sums the same terms in the same order as the serial one: the same bits. A jittered,
// squeezed cubic lattice of 16^3 spheres has more candidates and particles than one block of each pass.
TEST(Relaxation, EnergyAndGradientAreTheSameBitsOnAnyNumberOfThreads) {
    for (bool equalRadii : {true, false}) {
        Scene scene;
        std::mt19937_64 rng(5);
        std::uniform_real_distribution<double> jitter(-1e-3 * R, 1e-3 * R), spread(0.995, 1.005);
        const int side = 16;
        for (int i = 0; i < side; ++i)
            for (int j = 0; j < side; ++j)
                for (int k = 0; k < side; ++k)
                    scene.spheres.push_back({Eigen::Vector3d(1.998 * R * i + jitter(rng), 1.998 * R * j + jitter(rng),
                                                             R + 1.998 * R * k + jitter(rng)),
                                             equalRadii ? R : R * spread(rng)});
        scene.walls = {lowerPunch(), upperPunch(2.0 * R * side - 0.01 * R),
                       {"die", Cylinder{{15 * R, 15 * R}, 23.0 * R}}};
        scene.contactModel = ContactModel{StorakersPlastic({245e9, 10.0}), false};
        NeighbourCollider collider(NeighbourCollider::Params{});
        collider.refresh(scene);
        EnergyModel energy(1e-9);
        energy.bind(scene, contactModelOf(scene));
        std::vector<Eigen::VectorXd> gradients;
        std::vector<EnergyModel::Evaluation> evaluations;
        for (int n : {1, 2, 3}) {
            setThreads(n);
            gradients.emplace_back();
            evaluations.push_back(energy.evaluate(scene, gradients.back()));
        }
        setThreads(1);
        for (std::size_t k = 1; k < gradients.size(); ++k) {
            EXPECT_TRUE(gradients[k] == gradients[0]) << "threads " << k + 1;
            EXPECT_EQ(evaluations[k].energy, evaluations[0].energy);
            EXPECT_EQ(evaluations[k].maxResidual, evaluations[0].maxResidual);
            EXPECT_EQ(evaluations[k].meanForce, evaluations[0].meanForce);
            EXPECT_EQ(evaluations[k].forceContacts, evaluations[0].forceContacts);
            EXPECT_EQ(evaluations[k].maxRelativeOverlap, evaluations[0].maxRelativeOverlap);
        }
        EXPECT_GT(evaluations[0].forceContacts, 10);
    }
    EXPECT_THROW(setThreads(0), InputError);
}

TEST(Relaxation, CgBackendAgreesWithCholmod) {
    NewtonRelaxation::Params p;
    p.linearSolver = "cg";
    Rig cg = squeezedCrystal(p);
    Rig direct = squeezedCrystal({});
    cg.scene.run(1);
    direct.scene.run(1);
    ASSERT_TRUE(cg.scene.relaxation.converged);
    ASSERT_EQ(cg.scene.pairContacts.size(), direct.scene.pairContacts.size());
    for (std::size_t k = 0; k < cg.scene.pairContacts.size(); ++k)
        EXPECT_LT(relErr(cg.scene.pairContacts[k].force, direct.scene.pairContacts[k].force), 1e-6);
}
