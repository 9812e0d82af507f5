// StorakersPlastic with ElasticUnloading against closed forms: the unloading branch of one contact
// (F, gamma_r, initial slope 2 E* a_max, the wall's mirror convention, energy/force/stiffness by finite
// differences), a pair of spheres between punches loaded, unloaded and reloaded through the solvers, monotonic
// loading bit for bit the plastic law, the history under a retried step, a collider rebuild and a stiffness
// rescaling.
#include <gtest/gtest.h>

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/contact/UnloadingLaw.hpp"
#include "pkg/loading/PunchController.hpp"
#include "pkg/loading/PunchWithdrawal.hpp"
#include "pkg/relax/EnergyModel.hpp"
#include "pkg/relax/FireRelaxation.hpp"
#include "pkg/relax/GradientFlowRelaxation.hpp"
#include "pkg/relax/LbfgsRelaxation.hpp"
#include "pkg/relax/NewtonRelaxation.hpp"
#include "pkg/topology/NeighbourCollider.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace compacta;

namespace {

constexpr double R = 1.0 / 4096.0;
// A metal-like ratio E/kappa: the elastic part of a plastic overlap is a fraction of it (with the study's
// kappa = 245 GPa and a steel's E, 3 F_max / (4 E* a_max) would exceed gamma_max and gamma_r clamp at 0).
constexpr double kappa = 1e9, E = 200e9, nu = 0.3;

StorakersPlastic plastic(double m = 5.0) { return StorakersPlastic({kappa, m}); }
StorakersPlastic unloading(double m = 5.0, double e = E, double k = kappa) {
    return StorakersPlastic({k, m}, ElasticUnloading({e, nu}));
}
double pairModulus() { return E / (2.0 * (1.0 - nu * nu)); }  // E* of two spheres of one material

double relErr(double a, double b) { return std::abs(a - b) / std::abs(b); }

Wall lowerPunch() { return {"lower_punch", Plane{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ()}}; }
Wall upperPunch(double z) { return {"upper_punch", Plane{Eigen::Vector3d(0, 0, z), -Eigen::Vector3d::UnitZ()}}; }
void setUpperPunch(Scene& s, double z) { std::get<Plane>(s.walls[1].shape).point.z() = z; }

enum class Solver { Newton, Lbfgs, Fire, GradientFlow };

Scene makeScene(const StorakersPlastic& law, std::vector<Sphere> spheres, std::vector<Wall> walls, Solver solver) {
    Scene s;
    s.spheres = std::move(spheres);
    s.walls = std::move(walls);
    setContactModel(s, ContactModel{law, false});
    auto collider = std::make_shared<NeighbourCollider>(NeighbourCollider::Params{});
    std::shared_ptr<Engine> relax;
    if (solver == Solver::Newton) relax = std::make_shared<NewtonRelaxation>(NewtonRelaxation::Params{});
    if (solver == Solver::Lbfgs) relax = std::make_shared<LbfgsRelaxation>(LbfgsRelaxation::Params{});
    if (solver == Solver::Fire) relax = std::make_shared<FireRelaxation>(FireRelaxation::Params{});
    if (solver == Solver::GradientFlow)
        relax = std::make_shared<GradientFlowRelaxation>(GradientFlowRelaxation::Params{});
    s.engines = {collider, relax};
    return s;
}

// gamma on the increasing part of law (above gamma_r) where it carries force f, by bisection.
double overlapAt(const UnloadingLaw& law, double f) {
    double lo = law.residualOverlap(), hi = std::max(law.maxOverlap(), 1e-6 * R);
    while (law.force(hi) < f) hi *= 2.0;
    for (int k = 0; k < 200; ++k) {
        const double mid = 0.5 * (lo + hi);
        (law.force(mid) < f ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

// The closed form of the unloading branch, computed here from the plastic law and E*, not by UnloadingLaw.
struct Branch {
    double gammaMax, forceMax, radiusMax, gammaResidual;
    Branch(const PowerLaw& plasticLaw, double eStar, double gmax) : gammaMax(gmax) {
        forceMax = plasticLaw.coefficient * std::pow(gmax, plasticLaw.exponent);
        radiusMax = std::sqrt(plasticLaw.areaFactor * gmax);
        gammaResidual = std::max(0.0, gmax - 3.0 * forceMax / (4.0 * eStar * radiusMax));
    }
    double force(double gamma) const {
        if (gamma <= gammaResidual) return 0.0;
        return forceMax * std::pow((gamma - gammaResidual) / (gammaMax - gammaResidual), 1.5);
    }
};

}  // namespace

TEST(UnloadingLaw, BranchFollowsTheClosedForm) {
    for (double m : {1.0, 2.0, 5.0, 17.0}) {
        const PowerLaw plasticLaw = plastic(m).pair(R, 0.7 * R);
        const double gmax = 4e-3 * R;
        const UnloadingLaw law(plasticLaw, pairModulus(), gmax);
        const Branch ref(plasticLaw, pairModulus(), gmax);
        ASSERT_GT(ref.gammaResidual, 0.0) << "m = " << m;  // these constants give a positive residual overlap
        EXPECT_LT(relErr(law.residualOverlap(), ref.gammaResidual), 1e-12) << "m = " << m;
        EXPECT_EQ(law.maxForce(), plasticLaw.force(gmax));
        for (double s : {0.05, 0.3, 0.7, 0.999}) {
            const double gamma = ref.gammaResidual + s * (gmax - ref.gammaResidual);
            EXPECT_LT(relErr(law.force(gamma), ref.force(gamma)), 1e-12) << "m = " << m << ", s = " << s;
            // Contact radius: Hertz's on the branch, a_max sqrt(s).
            EXPECT_LT(relErr(law.contactRadius(gamma), ref.radiusMax * std::sqrt(s)), 1e-12);
        }
        EXPECT_EQ(law.force(ref.gammaResidual), 0.0);
        EXPECT_EQ(law.force(0.5 * ref.gammaResidual), 0.0);
        EXPECT_EQ(law.force(-R), 0.0);
        EXPECT_EQ(law.contactRadius(0.5 * ref.gammaResidual), 0.0);
        // Loading above gamma_max is the plastic law itself.
        for (double gamma : {gmax, 1.01 * gmax, 3.0 * gmax}) {
            EXPECT_EQ(law.force(gamma), plasticLaw.force(gamma));
            EXPECT_EQ(law.energy(gamma), plasticLaw.energy(gamma));
            EXPECT_EQ(law.stiffness(gamma), plasticLaw.stiffness(gamma));
        }
        // Continuous at gamma_max: force and energy (the branch meets the plastic law).
        const double below = gmax * (1.0 - 1e-12);
        EXPECT_LT(relErr(law.force(below), plasticLaw.force(gmax)), 1e-9);
        EXPECT_LT(relErr(law.energy(below), plasticLaw.energy(gmax)), 1e-9);
        // The branch's initial slope is the elastic contact stiffness 2 E* a_max.
        const double h = 1e-9 * gmax;
        const double slope = (law.force(gmax - h) - law.force(gmax - 2.0 * h)) / h;
        EXPECT_LT(relErr(slope, 2.0 * pairModulus() * ref.radiusMax), 1e-5) << "m = " << m;
        // Without history the law is the plastic law.
        const UnloadingLaw fresh(plasticLaw, pairModulus(), 0.0);
        EXPECT_FALSE(fresh.hasHistory());
        EXPECT_EQ(fresh.force(gmax), plasticLaw.force(gmax));
        EXPECT_EQ(fresh.energy(-R), 0.0);
    }
}

// A soft unloading modulus: 3 F_max / (4 E* a_max) exceeds gamma_max, gamma_r is clamped at 0.
TEST(UnloadingLaw, ResidualOverlapClampedAtZero) {
    const PowerLaw plasticLaw = plastic().pair(R, R);
    const double gmax = 0.05 * R;
    const UnloadingLaw law(plasticLaw, 1e-4 * kappa, gmax);
    EXPECT_EQ(law.residualOverlap(), 0.0);
    EXPECT_LT(relErr(law.force(0.5 * gmax), plasticLaw.force(gmax) * std::pow(0.5, 1.5)), 1e-12);
    EXPECT_GT(law.force(1e-9 * gmax), 0.0);
}

// Energy, force and stiffness consistent by central differences on the plastic branch and on the elastic
// branch, and the energy flat (the dissipated work) below gamma_r.
TEST(UnloadingLaw, EnergyForceStiffnessByFiniteDifferences) {
    for (double m : {1.0, 5.0}) {
        const PowerLaw plasticLaw = plastic(m).pair(R, R);
        const double gmax = 4e-3 * R;
        const UnloadingLaw law(plasticLaw, pairModulus(), gmax);
        const double gr = law.residualOverlap();
        for (double gamma : {gr + 0.2 * (gmax - gr), gr + 0.8 * (gmax - gr), 1.5 * gmax, 4.0 * gmax}) {
            const double h = 1e-5 * (gmax - gr);
            const double dW = (law.energy(gamma + h) - law.energy(gamma - h)) / (2.0 * h);
            const double dF = (law.force(gamma + h) - law.force(gamma - h)) / (2.0 * h);
            EXPECT_LT(relErr(dW, law.force(gamma)), 1e-7) << "m = " << m << ", gamma/gmax = " << gamma / gmax;
            EXPECT_LT(relErr(dF, law.stiffness(gamma)), 1e-6) << "m = " << m << ", gamma/gmax = " << gamma / gmax;
            double f, w, k;
            law.forceAndEnergy(gamma, f, w);
            EXPECT_EQ(f, law.force(gamma));
            EXPECT_EQ(w, law.energy(gamma));
            law.forceAndStiffness(gamma, f, k);
            EXPECT_LT(relErr(k, law.stiffness(gamma)), 1e-14);  // the plastic law's two forms, one ulp apart
        }
        EXPECT_EQ(law.energy(0.5 * gr), law.energyFloor());
        EXPECT_EQ(law.energy(-R), law.energyFloor());
        EXPECT_GT(law.energyFloor(), 0.0);  // loading dissipated work
        EXPECT_EQ(law.stiffness(0.5 * gr), 0.0);
    }
}

// Mirror convention: a sphere pressed by delta on a wall follows the pair law of two such spheres at
// gamma_w = 2 delta. On the branch dF/d delta = 2 (2 E* a_max) = 2 E/(1 - nu^2) a_max: the elastic stiffness
// 2 E*_flat a of a sphere on a rigid flat, E*_flat = E/(1 - nu^2), with the sphere-on-flat imprint radius.
TEST(UnloadingLaw, WallMirrorGivesTheRigidFlatStiffness) {
    Scene s;
    s.walls = {lowerPunch()};
    setContactModel(s, ContactModel{unloading(), false});
    const ContactModel& model = contactModelOf(s);
    const double deltaMax = 2e-3 * R;
    const UnloadingLaw wall = model.wallWithHistory(R, s.walls[0], 2.0 * deltaMax);
    const double h = 1e-7 * deltaMax;
    const double slope = (wall.force(2.0 * (deltaMax - h)) - wall.force(2.0 * (deltaMax - 2.0 * h))) / h;
    const double flatModulus = E / (1.0 - nu * nu);
    // Storakers sphere on a rigid flat: a^2 = 2 c^2 R delta.
    const double imprint = std::sqrt(2.0 * plastic().c2() * R * deltaMax);
    EXPECT_LT(relErr(wall.contactRadius(2.0 * deltaMax), imprint), 1e-12);
    EXPECT_LT(relErr(slope, 2.0 * flatModulus * imprint), 1e-5);
}

TEST(UnloadingLaw, InputErrors) {
    EXPECT_THROW(ElasticUnloading({-1.0, 0.3}), InputError);
    EXPECT_THROW(ElasticUnloading({E, 0.5}), InputError);
    EXPECT_THROW(ElasticUnloading({std::nan(""), 0.3}), InputError);
    try {
        ElasticUnloading({0.0, 0.3});
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("E must be"), std::string::npos) << e.what();
    }
}

namespace {
// Two unequal spheres on the axis between the punches: the three contacts carry one force f, and the gap
// closes by gamma_pair(f) + gamma_w1(f)/2 + gamma_w2(f)/2, each from its own branch.
struct TwoSpheres {
    double r1 = R, r2 = 0.7 * R;
    double reach() const { return 2.0 * r1 + 2.0 * r2; }
    std::vector<Sphere> spheres() const {
        return {{Eigen::Vector3d(0, 0, r1), r1}, {Eigen::Vector3d(0, 0, 2 * r1 + r2), r2}};
    }
    // The equilibrium force at squeeze (reach - H), for the committed histories of the three contacts.
    static double force(const Scene& s, double squeeze) {
        const ContactModel& model = contactModelOf(s);
        const double r1 = s.spheres[0].radius, r2 = s.spheres[1].radius;
        const UnloadingLaw pair = model.pairWithHistory(r1, r2, s.contactHistory.pair(0, 1));
        const UnloadingLaw w1 = model.wallWithHistory(r1, s.walls[0], s.contactHistory.wall(0, 0));
        const UnloadingLaw w2 = model.wallWithHistory(r2, s.walls[1], s.contactHistory.wall(1, 1));
        auto closure = [&](double f) { return overlapAt(pair, f) + 0.5 * overlapAt(w1, f) + 0.5 * overlapAt(w2, f); };
        double lo = 0.0, hi = 1e-9;
        while (closure(hi) < squeeze) hi *= 2.0;
        for (int k = 0; k < 200; ++k) {
            const double mid = 0.5 * (lo + hi);
            (closure(mid) < squeeze ? lo : hi) = mid;
        }
        return 0.5 * (lo + hi);
    }
};

void expectAllContactsCarry(const Scene& s, double f, double tol, const std::string& where) {
    ASSERT_EQ(s.pairContacts.size(), 1u) << where;
    ASSERT_EQ(s.wallContacts.size(), 2u) << where;
    EXPECT_LT(relErr(s.pairContacts[0].force, f), tol) << where;
    for (const WallContact& c : s.wallContacts) EXPECT_LT(relErr(c.force, f), tol) << where << ", wall " << c.wall;
}
}  // namespace

namespace {
const char* nameOf(Solver s) {
    switch (s) {
        case Solver::Newton: return "newton";
        case Solver::Lbfgs: return "lbfgs";
        case Solver::Fire: return "fire";
        case Solver::GradientFlow: return "gradient_flow";
    }
    return "?";
}
// gtest prints a parameter in every test's description (ctest -N shows it): its name, not its bytes.
void PrintTo(Solver s, std::ostream* os) { *os << nameOf(s); }
}  // namespace

class UnloadingSolver : public ::testing::TestWithParam<Solver> {};

// Load to gamma_max in steps, unload part of the way, reload past gamma_max: on the branch the force is the
// closed form with the committed gamma_max of each contact, the pair's residual overlap is the formula's, and
// reloading returns to the plastic curve (the path-independent law's force) once past gamma_max.
TEST_P(UnloadingSolver, TwoSpheresLoadUnloadReload) {
    const TwoSpheres geo;
    Scene s = makeScene(unloading(), geo.spheres(), {lowerPunch(), upperPunch(geo.reach())}, GetParam());
    Scene reference = makeScene(plastic(), geo.spheres(), {lowerPunch(), upperPunch(geo.reach())}, GetParam());
    const double tol = 1e-6;
    const double maxSqueeze = 6e-3 * R;
    for (double squeeze : {2e-3 * R, 4e-3 * R, maxSqueeze}) {
        for (Scene* sc : {&s, &reference}) {
            setUpperPunch(*sc, geo.reach() - squeeze);
            sc->run(1);
            ASSERT_TRUE(sc->relaxation.converged);
        }
        expectAllContactsCarry(s, reference.pairContacts[0].force, tol, "loading");
    }
    const double gammaMax = s.pairContacts[0].overlap;
    EXPECT_EQ(s.contactHistory.pair(0, 1), gammaMax);
    EXPECT_EQ(s.pairContacts[0].maxOverlap, gammaMax);
    const double fMax = s.pairContacts[0].force;

    // Unload: the punch rises; each contact follows its branch.
    for (double squeeze : {5.5e-3 * R, 5e-3 * R}) {
        setUpperPunch(s, geo.reach() - squeeze);
        s.run(1);
        ASSERT_TRUE(s.relaxation.converged);
        const double f = TwoSpheres::force(s, squeeze);
        EXPECT_LT(f, fMax);
        expectAllContactsCarry(s, f, tol, "unloading at squeeze/R = " + std::to_string(squeeze / R));
        // The pair force is the branch formula at the pair's overlap.
        const Branch pairBranch(contactModelOf(s).pair(geo.r1, geo.r2), pairModulus(), gammaMax);
        EXPECT_LT(relErr(s.pairContacts[0].force, pairBranch.force(s.pairContacts[0].overlap)), 1e-9);
        EXPECT_EQ(s.contactHistory.pair(0, 1), gammaMax);  // unloading does not move the history
        // Below the plastic law's force at this overlap: the branch is stiffer.
        EXPECT_LT(s.pairContacts[0].force, 0.9 * contactModelOf(s).pair(geo.r1, geo.r2).force(s.pairContacts[0].overlap));
    }
    // Reload past the largest squeeze: back on the plastic curve.
    for (double squeeze : {5.8e-3 * R, 7e-3 * R}) {
        for (Scene* sc : {&s, &reference}) {
            setUpperPunch(*sc, geo.reach() - squeeze);
            sc->run(1);
            ASSERT_TRUE(sc->relaxation.converged);
        }
        if (squeeze < maxSqueeze) {
            EXPECT_LT(relErr(s.pairContacts[0].force, TwoSpheres::force(s, squeeze)), tol);
        } else {
            expectAllContactsCarry(s, reference.pairContacts[0].force, tol, "reloaded past gamma_max");
            EXPECT_GT(s.contactHistory.pair(0, 1), gammaMax);
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Solvers, UnloadingSolver,
                         ::testing::Values(Solver::Newton, Solver::Lbfgs, Solver::Fire, Solver::GradientFlow),
                         [](const auto& info) { return std::string(nameOf(info.param)); });

// The residual overlap: a pair squeezed, then released until the punches no longer touch. The pair keeps
// gamma_r of the formula, with no force (and so do the walls, each at its own residual).
TEST(Unloading, ReleasedPairKeepsTheResidualOverlap) {
    const TwoSpheres geo;
    Scene s = makeScene(unloading(), geo.spheres(), {lowerPunch(), upperPunch(geo.reach())}, Solver::Newton);
    const double squeeze = 6e-3 * R;
    setUpperPunch(s, geo.reach() - squeeze);
    s.run(1);
    const double gammaMax = s.pairContacts[0].overlap;
    setUpperPunch(s, geo.reach() + 0.1 * R);  // far: no contact can carry force
    s.run(1);
    ASSERT_TRUE(s.relaxation.converged);
    const Branch pairBranch(contactModelOf(s).pair(geo.r1, geo.r2), pairModulus(), gammaMax);
    // The solver leaves the pair anywhere on its zero-force plateau (gamma <= gamma_r): no force anywhere.
    for (const PairContact& c : s.pairContacts) {
        EXPECT_LE(c.overlap, pairBranch.gammaResidual * (1.0 + 1e-12));
        EXPECT_EQ(c.force, 0.0);
    }
    for (const WallContact& c : s.wallContacts) EXPECT_EQ(c.force, 0.0);
    EXPECT_EQ(s.contactHistory.pair(0, 1), gammaMax);
}

namespace {
// Random spheres of unequal radii in a die, lightly overlapping: a bed with many contacts.
std::vector<Sphere> smallBed(int n, unsigned seed, double& top) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Sphere> s;
    const double side = 6.0 * R;
    int layer = 0;
    while (static_cast<int>(s.size()) < n) {
        for (int i = 0; i < 3 && static_cast<int>(s.size()) < n; ++i)
            for (int j = 0; j < 3 && static_cast<int>(s.size()) < n; ++j) {
                const double r = R * (0.9 + 0.2 * u(rng));
                const Eigen::Vector3d x(-side / 3 + 2.0 * R * i + 0.2 * R * (u(rng) - 0.5),
                                        -side / 3 + 2.0 * R * j + 0.2 * R * (u(rng) - 0.5), R + 1.9 * R * layer);
                s.push_back({x, r});
            }
        ++layer;
    }
    top = 0.0;
    for (const Sphere& sp : s) top = std::max(top, sp.position.z() + sp.radius);
    return s;
}
}  // namespace

// Monotonic loading: the history law runs the plastic law's arithmetic, so its path is the path-independent
// law's bit for bit (positions and forces compared with ==), as long as no contact unloads. Two beds where
// none does, compressed by the punch with its affine predictor: a chain of unequal spheres (a law per pair,
// the scalar path) and a simple cubic crystal of equal spheres with its columns offset at random (one law, the
// vectorized path; the offsets make every solve iterate).
TEST(Unloading, MonotonicLoadingIsBitForBitThePlasticLaw) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Sphere> chain;
    double z = 0.0;
    for (int k = 0; k < 6; ++k) {
        const double r = R * (0.8 + 0.4 * (k % 3) / 2.0);
        chain.push_back({Eigen::Vector3d(0.0, 0.0, z + r), r});
        z += 2.0 * r;
    }
    const double chainTop = z;
    std::vector<Sphere> crystal;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const Eigen::Vector3d offset(0.02 * R * u(rng), 0.02 * R * u(rng), 0.0);
            for (int k = 0; k < 4; ++k)
                crystal.push_back({Eigen::Vector3d(2.05 * R * i, 2.05 * R * j, R + 2.0 * R * k) + offset, R});
        }
    struct Case {
        std::string name;
        std::vector<Sphere> spheres;
        std::vector<Wall> walls;
    };
    const std::vector<Case> cases{
        {"chain", chain, {lowerPunch(), upperPunch(chainTop)}},
        {"crystal", crystal, {lowerPunch(), upperPunch(8.0 * R), {"die", Cylinder{{2.05 * R, 2.05 * R}, 3.2 * R}}}}};
    for (const Case& c : cases)
        for (Solver solver : {Solver::Newton, Solver::Lbfgs, Solver::Fire}) {
            const std::string where = c.name + " " + nameOf(solver);
            Scene a = makeScene(plastic(), c.spheres, c.walls, solver);
            Scene b = makeScene(unloading(), c.spheres, c.walls, solver);
            for (Scene* sc : {&a, &b}) {
                PunchController::Params p;
                p.strainIncrement = 2e-3;
                p.jammingIncrement = 0.0;  // uniform steps: the chain has no die, by which the schedule measures density
                sc->engines.insert(sc->engines.begin(), std::make_shared<PunchController>(p));
            }
            long iterations = 0;
            for (int step = 1; step <= 8; ++step) {
                a.run(1);
                b.run(1);
                ASSERT_TRUE(a.relaxation.converged && b.relaxation.converged) << where;
                iterations += b.relaxation.iterations;
                for (std::size_t p = 0; p < a.spheres.size(); ++p)
                    ASSERT_EQ(a.spheres[p].position, b.spheres[p].position) << where << ", step " << step << ", sphere " << p;
                ASSERT_EQ(a.pairContacts.size(), b.pairContacts.size()) << where;
                for (std::size_t k = 0; k < a.pairContacts.size(); ++k) {
                    EXPECT_EQ(a.pairContacts[k].force, b.pairContacts[k].force) << where;
                    EXPECT_EQ(b.pairContacts[k].overlap, b.pairContacts[k].maxOverlap) << where << ": a contact unloaded";
                }
                ASSERT_EQ(a.wallContacts.size(), b.wallContacts.size()) << where;
                for (std::size_t k = 0; k < a.wallContacts.size(); ++k)
                    EXPECT_EQ(a.wallContacts[k].force, b.wallContacts[k].force) << where;
            }
            EXPECT_GT(b.pairContacts.size(), c.spheres.size() / 2) << where;
            EXPECT_GT(iterations, 8) << where << ": the solves did work";
        }
}

namespace {
// Fails its first run of every step after pushing the punch down hard and evaluating the contacts there:
// whatever a failed attempt saw must not reach the committed history.
class FailsFirstAttempt final : public Engine {
public:
    double deepZ = 0.0;
    int attempts = 0;
    void run(Scene& s) override {
        if (attempts++ > 0) return;
        setUpperPunch(s, deepZ);
        evaluateContacts(s);
        throw ConvergenceError(s.step(), 1.0, "test: the first attempt fails");
    }
    bool canRefine() const override { return true; }
    bool refine() override { return true; }
    const char* typeName() const override { return "FailsFirstAttempt"; }
};
}  // namespace

TEST(Unloading, RetriedStepSeesTheCommittedState) {
    const TwoSpheres geo;
    Scene s = makeScene(unloading(), geo.spheres(), {lowerPunch(), upperPunch(geo.reach() - 4e-3 * R)}, Solver::Newton);
    s.run(1);
    const double committed = s.contactHistory.pair(0, 1);
    ASSERT_GT(committed, 0.0);
    // Next step: the first attempt pushes to a much deeper squeeze and fails; the retry (the scene restores
    // the walls) unloads slightly instead.
    auto failing = std::make_shared<FailsFirstAttempt>();
    failing->deepZ = geo.reach() - 20e-3 * R;
    auto rise = std::make_shared<PunchWithdrawal>(PunchWithdrawal::Params{1e-3 * R, true, true});
    s.engines.insert(s.engines.begin(), failing);
    s.engines.insert(s.engines.begin(), rise);
    s.run(1);
    EXPECT_EQ(s.stepRetries, 1);
    EXPECT_EQ(failing->attempts, 2);
    // The retried step unloaded from the committed state: history unchanged, the force on the branch.
    EXPECT_EQ(s.contactHistory.pair(0, 1), committed);
    const double squeeze = geo.reach() - std::get<Plane>(s.walls[1].shape).point.z();
    EXPECT_LT(relErr(s.pairContacts[0].force, TwoSpheres::force(s, squeeze)), 1e-6);
}

namespace {
// An 18-sphere bed (seed) squeezed by 0.03 R, then unloaded to a squeeze of `unloadTo` R (Newton): many of its
// contacts on their unloading branch.
Scene loadedThenUnloaded(unsigned seed, double unloadTo) {
    double top = 0.0;
    const std::vector<Sphere> bed = smallBed(18, seed, top);
    Scene s = makeScene(unloading(), bed, {lowerPunch(), upperPunch(top), {"die", Cylinder{{0.0, 0.0}, 3.2 * R}}},
                        Solver::Newton);
    setUpperPunch(s, top - 0.03 * R);
    s.run(1);
    setUpperPunch(s, top - unloadTo * R);
    s.run(1);
    return s;
}
}  // namespace

// The history is keyed by the particle pair: a rebuild that lists the candidates in another order gives the
// same energy and forces, and the unloaded contact stays on its branch.
TEST(Unloading, StateSurvivesAColliderRebuild) {
    Scene s = loadedThenUnloaded(3, 0.02);
    ASSERT_TRUE(s.relaxation.converged);
    int onBranch = 0;
    for (const PairContact& c : s.pairContacts) onBranch += c.overlap < c.maxOverlap;
    ASSERT_GT(onBranch, 5);

    EnergyModel model(1e-9);
    model.bind(s, contactModelOf(s));
    Eigen::VectorXd g1, g2;
    const EnergyModel::Evaluation ev1 = model.evaluate(s, g1);
    const double e1 = ev1.energy;
    // A rebuild that lists the candidates in reverse order.
    std::reverse(s.candidates.begin(), s.candidates.end());
    ++s.colliderBuilds;
    model.bind(s, contactModelOf(s));
    const double e2 = model.evaluate(s, g2).energy;
    EXPECT_LT(std::abs(e2 - e1), 1e-12 * std::abs(e1));
    EXPECT_LT((g2 - g1).lpNorm<Eigen::Infinity>(), 1e-12 * ev1.meanForce);  // forces summed in another order
    // Drop every candidate: a contact that is no candidate keeps the work it dissipated in the energy, so the
    // energy is the sum of the floors of every history entry (walls count half, as W(2 delta)/2).
    const auto candidates = s.candidates;
    const auto wallCandidates = s.wallCandidates;
    s.candidates.clear();
    s.wallCandidates.clear();
    ++s.colliderBuilds;
    model.bind(s, contactModelOf(s));
    Eigen::VectorXd g3;
    const double e3 = model.evaluate(s, g3).energy * model.forceUnit();
    const ContactModel& law = contactModelOf(s);
    double floors = 0.0;
    for (const auto& [key, gmax] : s.contactHistory.pairs()) {
        int i, j;
        ContactHistory::bodiesOf(key, i, j);
        floors += law.pairWithHistory(s.spheres[i].radius, s.spheres[j].radius, gmax).energyFloor();
    }
    for (const auto& [key, gmax] : s.contactHistory.walls()) {
        int p, w;
        ContactHistory::bodiesOf(key, p, w);
        floors += 0.5 * law.wallWithHistory(s.spheres[p].radius, s.walls[w], gmax).energyFloor();
    }
    EXPECT_GT(floors, 0.0);
    EXPECT_LT(relErr(e3, floors), 1e-12);
    EXPECT_EQ(g3.lpNorm<Eigen::Infinity>(), 0.0);
    s.candidates = candidates;
    s.wallCandidates = wallCandidates;
    ++s.colliderBuilds;
    model.bind(s, contactModelOf(s));
    Eigen::VectorXd g4;
    EXPECT_LT(std::abs(model.evaluate(s, g4).energy - e1), 1e-12 * std::abs(e1));
}

// Energy, gradient and Hessian of a scene with unloaded contacts, by finite differences (the solvers minimise
// this energy for the frozen history).
TEST(Unloading, EnergyGradientHessianByFiniteDifferences) {
    Scene s = loadedThenUnloaded(5, 0.022);
    // Displace off equilibrium a little so that forces are not balanced.
    std::mt19937 rng(2);
    std::normal_distribution<double> n01;
    for (Sphere& sp : s.spheres) sp.position += 2e-4 * R * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    int onBranch = 0;
    evaluateContacts(s);
    for (const PairContact& c : s.pairContacts) onBranch += c.overlap < c.maxOverlap && c.force > 0.0;
    ASSERT_GT(onBranch, 3);

    EnergyModel model(1e-9);
    model.bind(s, contactModelOf(s));
    Eigen::VectorXd g;
    const EnergyModel::Evaluation ev = model.evaluate(s, g);
    EXPECT_LT(relErr(model.energy(s), ev.energy), 1e-13);
    model.assembleHessian(s, false);
    const Eigen::SparseMatrix<double> lower = model.hessian();
    const Eigen::MatrixXd H = Eigen::MatrixXd(lower).selfadjointView<Eigen::Lower>();
    const double h = 1e-9 * R;
    double worstG = 0.0, worstH = 0.0;
    const double gScale = ev.meanForce, hScale = H.lpNorm<Eigen::Infinity>();
    for (Eigen::Index d = 0; d < g.size(); ++d) {
        const int p = static_cast<int>(d / 3), axis = static_cast<int>(d % 3);
        Eigen::VectorXd gp, gm;
        s.spheres[p].position[axis] += h;
        const double ep = model.evaluate(s, gp).energy;
        s.spheres[p].position[axis] -= 2.0 * h;
        const double em = model.evaluate(s, gm).energy;
        s.spheres[p].position[axis] += h;
        worstG = std::max(worstG, std::abs((ep - em) / (2.0 * h) - g[d]));
        worstH = std::max(worstH, ((gp - gm) / (2.0 * h) - H.col(d)).lpNorm<Eigen::Infinity>());
    }
    EXPECT_LT(worstG, 1e-5 * gScale);
    EXPECT_LT(worstH, 1e-4 * hScale);
}

// Forces are scale-free: kappa and E multiplied together give the same path, bit for bit, in units of the
// stiffness (positions compared with ==).
TEST(Unloading, KappaAndEScaledTogetherGiveTheSamePath) {
    double top = 0.0;
    const std::vector<Sphere> bed = smallBed(18, 11, top);
    const std::vector<Wall> walls = {lowerPunch(), upperPunch(top), {"die", Cylinder{{0.0, 0.0}, 3.2 * R}}};
    const double factor = std::ldexp(1.0, 40);
    Scene a = makeScene(unloading(5.0, E, kappa), bed, walls, Solver::Lbfgs);
    Scene b = makeScene(unloading(5.0, E * factor, kappa * factor), bed, walls, Solver::Lbfgs);
    for (double z : {top - 0.03 * R, top - 0.02 * R, top - 0.025 * R, top - 0.035 * R}) {
        for (Scene* sc : {&a, &b}) {
            setUpperPunch(*sc, z);
            sc->run(1);
        }
        for (std::size_t p = 0; p < a.spheres.size(); ++p) ASSERT_EQ(a.spheres[p].position, b.spheres[p].position);
        for (std::size_t k = 0; k < a.pairContacts.size(); ++k)
            EXPECT_EQ(a.pairContacts[k].force * factor, b.pairContacts[k].force);
    }
}
