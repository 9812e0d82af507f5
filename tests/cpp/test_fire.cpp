// The matrix-free solvers, FireRelaxation, LbfgsRelaxation and GradientFlowRelaxation, against closed forms and against
// the Newton solver on the same scene: two unequal spheres between punches and a chain of n spheres (with a
// rattler) for Hertz and Storakers laws, at tol 1e-9; the reported statistics; ConvergenceError on a tiny
// step budget and on a stalled solve; InputError without collider or with bad parameters.
#include <gtest/gtest.h>

#include "ClosedForms.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/relax/FireRelaxation.hpp"
#include "pkg/relax/GradientFlowRelaxation.hpp"
#include "pkg/relax/LbfgsRelaxation.hpp"
#include "pkg/relax/NewtonRelaxation.hpp"
#include "pkg/relax/SolverSupport.hpp"
#include "pkg/topology/NeighbourCollider.hpp"

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

using namespace compacta;

namespace {

constexpr double R = 1.0 / 4096.0;

struct LawCase {
    std::string name;
    ContactLaw law;
};

std::vector<LawCase> laws() {
    return {{"hertz", HertzElastic({10e9, 0.3})},
            {"storakers_m1", StorakersPlastic({245e9, 1.0})},
            {"storakers_m5", StorakersPlastic({245e9, 5.0})},
            {"storakers_m17", StorakersPlastic({245e9, 17.0})}};
}

Wall lowerPunch() { return {"lower_punch", Plane{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ()}}; }
Wall upperPunch(double z) { return {"upper_punch", Plane{Eigen::Vector3d(0, 0, z), -Eigen::Vector3d::UnitZ()}}; }

// A scene with a collider and the given static solver.
Scene makeScene(const ContactLaw& law, std::vector<Sphere> spheres, std::vector<Wall> walls,
                std::shared_ptr<Engine> solver) {
    Scene s;
    s.spheres = std::move(spheres);
    s.walls = std::move(walls);
    s.contactModel = ContactModel{law, false};
    s.engines = {std::make_shared<NeighbourCollider>(NeighbourCollider::Params{}),
                 std::move(solver)};
    return s;
}

std::shared_ptr<FireRelaxation> fire(double tol = 1e-9, int maxIterations = 200000) {
    FireRelaxation::Params p;
    p.tol = tol;
    p.maxIterations = maxIterations;
    return std::make_shared<FireRelaxation>(p, "fire");
}

std::shared_ptr<LbfgsRelaxation> lbfgs(double tol = 1e-9, int maxIterations = 50000) {
    LbfgsRelaxation::Params p;
    p.tol = tol;
    p.maxIterations = maxIterations;
    return std::make_shared<LbfgsRelaxation>(p, "lbfgs");
}

std::shared_ptr<GradientFlowRelaxation> flow(double tol = 1e-9, long maxIterations = 2000000) {
    GradientFlowRelaxation::Params p;
    p.tol = tol;
    p.maxIterations = maxIterations;
    return std::make_shared<GradientFlowRelaxation>(p, "flow");
}

std::shared_ptr<NewtonRelaxation> newton() {
    return std::make_shared<NewtonRelaxation>(NewtonRelaxation::Params{}, "newton");
}

// gamma with law.force(gamma) = f; the bracket starts at a micro-overlap of this test's radius.
double invert(const PowerLaw& law, double f) { return closed_form::invert(law, f, 1e-6 * R); }
using closed_form::relErr;
using closed_form::solveForce;

// The matrix-free solvers evaluate the energy at least once per iteration and solve no linear system.
void expectMatrixFreeStats(const Scene& s, double tol) {
    const RelaxationStats& st = s.relaxation;
    EXPECT_TRUE(st.converged);
    EXPECT_TRUE(st.jammed);
    EXPECT_LE(st.residual, tol);
    EXPECT_GT(st.iterations, 0);
    EXPECT_GT(st.energyEvaluations, st.iterations);  // the first evaluation precedes the first iteration
    EXPECT_EQ(st.linearSolves, 0);
    EXPECT_EQ(st.cgIterations, 0);
    EXPECT_EQ(st.factorSeconds, 0.0);
    EXPECT_GT(st.meanForce, 0.0);
    EXPECT_GE(st.seconds, st.assemblySeconds + st.colliderSeconds);
}

// Two spheres squeezed between the punches: at a tolerance no arithmetic reaches (tol 1e-300) the residual
// freezes at round-off. The ConvergenceError's text, without retries.
std::string whyAHopelessSolveFails(std::shared_ptr<Engine> solver) {
    Scene scene = makeScene(HertzElastic({10e9, 0.3}),
                            {{Eigen::Vector3d(0, 0, 0.999 * R), R}, {Eigen::Vector3d(0, 0, 2.997 * R), R}},
                            {lowerPunch(), upperPunch(3.995 * R)}, std::move(solver));
    scene.maxStepRetries = 0;
    try {
        scene.run(1);
    } catch (const ConvergenceError& e) {
        return e.why();
    }
    ADD_FAILURE() << "a tolerance of 1e-300 was met";
    return "";
}

// A chain of five spheres relaxed with a budget of a few iterations: the ConvergenceError of step 0.
void expectBudgetError(std::shared_ptr<Engine> solver, const std::string& text) {
    const int n = 5;
    const double gamma = 2e-3 * R, H = 2.0 * R * n - n * gamma;
    std::vector<Sphere> s;
    for (int k = 0; k < n; ++k) s.push_back({Eigen::Vector3d(0, 0, R + 2.0 * R * k), R});
    Scene scene = makeScene(HertzElastic({10e9, 0.3}), s, {lowerPunch(), upperPunch(H)}, std::move(solver));
    try {
        scene.run(1);
        FAIL() << "expected ConvergenceError";
    } catch (const ConvergenceError& e) {
        EXPECT_EQ(e.step(), 0);
        EXPECT_GT(e.residual(), 1e-9);
        EXPECT_NE(e.why().find(text), std::string::npos) << e.why();
    }
}

// A one-sphere scene whose engine list holds the solver alone: InputError (no collider to refresh).
void expectInputErrorWithoutCollider(std::shared_ptr<Engine> solver) {
    Scene scene;
    scene.spheres = {{Eigen::Vector3d(0, 0, R), R}};
    scene.walls = {lowerPunch(), upperPunch(1.99 * R)};
    scene.contactModel = ContactModel{HertzElastic({10e9, 0.3}), false};
    scene.engines = {std::move(solver)};
    EXPECT_THROW(scene.run(1), InputError);
}

class FireLaw : public ::testing::TestWithParam<LawCase> {};

// gtest prints a parameter in every test's description (ctest -N shows it): its name, not its bytes.
void PrintTo(const LawCase& c, std::ostream* os) { *os << c.name; }

}  // namespace

// Two unequal spheres on the axis between the punches: one force f through the three contacts with
// delta_1(f) + gamma(f) + delta_2(f) = squeeze; FIRE, L-BFGS and Newton agree with it and with each other.
TEST_P(FireLaw, TwoSpheresBetweenTwoPunchesMatchNewton) {
    const double r1 = R, r2 = 0.7 * R, squeeze = 3e-3 * R;
    const double H = 2.0 * r1 + 2.0 * r2 - squeeze;
    const std::vector<Sphere> spheres{{Eigen::Vector3d(0, 0, r1), r1}, {Eigen::Vector3d(0, 0, 2 * r1 + r2), r2}};
    Scene q = makeScene(GetParam().law, spheres, {lowerPunch(), upperPunch(H)}, newton());
    q.run(1);
    for (const std::shared_ptr<Engine>& solver :
         {std::shared_ptr<Engine>(fire()), std::shared_ptr<Engine>(lbfgs()), std::shared_ptr<Engine>(flow())}) {
    SCOPED_TRACE(solver->typeName());
    Scene f = makeScene(GetParam().law, spheres, {lowerPunch(), upperPunch(H)}, solver);
    f.run(1);
    expectMatrixFreeStats(f, 1e-9);

    const ContactModel& model = contactModelOf(f);
    const PowerLaw pair = model.pair(r1, r2), w1 = model.wall(r1, f.walls[0]), w2 = model.wall(r2, f.walls[1]);
    const double force = solveForce(
        [&](double x) { return 0.5 * invert(w1, x) + invert(pair, x) + 0.5 * invert(w2, x); }, squeeze);
    ASSERT_EQ(f.pairContacts.size(), 1u);
    ASSERT_EQ(f.wallContacts.size(), 2u);
    ASSERT_EQ(q.pairContacts.size(), 1u);
    EXPECT_LT(relErr(f.pairContacts[0].force, force), 1e-6);
    EXPECT_LT(relErr(f.pairContacts[0].force, q.pairContacts[0].force), 1e-6);
    for (std::size_t k = 0; k < 2; ++k) {
        EXPECT_LT(relErr(f.wallContacts[k].force, force), 1e-6) << "wall " << f.wallContacts[k].wall;
        EXPECT_LT(relErr(f.wallContacts[k].force, q.wallContacts[k].force), 1e-6);
    }
    for (const Sphere& s : f.spheres) EXPECT_EQ(s.position.head<2>().norm(), 0.0);
    }
}

// A chain of n identical spheres: every contact carries F(gamma), gamma = (2Rn - H)/n; a rattler off the
// chain stays where it is. FIRE, L-BFGS and Newton reach the same forces.
TEST_P(FireLaw, ChainOfNSpheresMatchesNewton) {
    for (const auto& [n, gammaOverR] : std::vector<std::pair<int, double>>{{2, 2e-3}, {5, 2e-3}, {12, 2e-3}, {5, 0.08}}) {
        const double gamma = gammaOverR * R;
        const double H = 2.0 * R * n - n * gamma;
        std::vector<Sphere> s;
        // Start off the solution: each sphere 0.2 gamma above its equilibrium height.
        for (int k = 0; k < n; ++k) s.push_back({Eigen::Vector3d(0, 0, R - 0.5 * gamma + (2.0 * R - gamma) * k + 0.2 * gamma), R});
        s.push_back({Eigen::Vector3d(6.0 * R, 0.0, 0.5 * H), R});  // rattler
        Scene q = makeScene(GetParam().law, s, {lowerPunch(), upperPunch(H)}, newton());
        q.run(1);
        for (const std::shared_ptr<Engine>& solver :
             {std::shared_ptr<Engine>(fire()), std::shared_ptr<Engine>(lbfgs()), std::shared_ptr<Engine>(flow())}) {
        SCOPED_TRACE(solver->typeName());
        Scene f = makeScene(GetParam().law, s, {lowerPunch(), upperPunch(H)}, solver);
        f.run(1);
        expectMatrixFreeStats(f, 1e-9);
        const double force = contactModelOf(f).pair(R, R).force(gamma);
        ASSERT_EQ(f.pairContacts.size(), static_cast<std::size_t>(n - 1));
        ASSERT_EQ(q.pairContacts.size(), f.pairContacts.size());
        ASSERT_EQ(f.wallContacts.size(), 2u);
        for (std::size_t k = 0; k < f.pairContacts.size(); ++k) {
            EXPECT_LT(relErr(f.pairContacts[k].force, force), 1e-6) << "n = " << n << ", pair " << k;
            EXPECT_LT(relErr(f.pairContacts[k].force, q.pairContacts[k].force), 1e-6) << "n = " << n;
        }
        for (std::size_t k = 0; k < 2; ++k) {
            EXPECT_LT(relErr(f.wallContacts[k].force, force), 1e-6) << "n = " << n;
            EXPECT_LT(relErr(f.wallContacts[k].force, q.wallContacts[k].force), 1e-6);
        }
        EXPECT_EQ(f.spheres[n].position, Eigen::Vector3d(6.0 * R, 0.0, 0.5 * H));
        std::printf("[ %-8s ] %s n=%d gamma/R=%g: %d iterations, %d Newton iterations\n", solver->typeName(),
                    GetParam().name.c_str(), n, gammaOverR, f.relaxation.iterations, q.relaxation.iterations);
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Laws, FireLaw, ::testing::ValuesIn(laws()),
                         [](const ::testing::TestParamInfo<LawCase>& info) { return info.param.name; });

TEST(Fire, ConvergenceErrorOnATinyStepBudget) { expectBudgetError(fire(1e-9, 3), "after 3 FIRE steps"); }

TEST(Fire, InputErrorWithoutCollider) { expectInputErrorWithoutCollider(fire()); }

TEST(Fire, RejectsBadParameters) {
    FireRelaxation::Params p;
    p.fDec = 1.5;
    EXPECT_THROW(FireRelaxation(p, ""), InputError);
    p = {};
    p.dtMaxFactor = 20.0;  // dt_max = 2 / sqrt(k_max): beyond the explicit stability bound
    EXPECT_THROW(FireRelaxation(p, ""), InputError);
    p = {};
    p.maxIterations = 0;
    EXPECT_THROW(FireRelaxation(p, ""), InputError);
}

// An unset budget is max(1 000 000, 25 N) FIRE steps, and a run uses it: at a tolerance no arithmetic reaches
// (the residual of a squeezed column freezes at round-off), the error names the automatic budget.
TEST(Fire, AnUnsetBudgetIsTheAutomaticOne) {
    EXPECT_EQ(FireRelaxation::kLimits.budget(0), 1000000);
    EXPECT_EQ(FireRelaxation::kLimits.budget(22180), 1000000);
    EXPECT_EQ(FireRelaxation::kLimits.budget(40000), 1000000);
    EXPECT_EQ(FireRelaxation::kLimits.budget(50000), 1250000);

    FireRelaxation::Params p;
    p.tol = 1e-300;
    p.stallWindow = 1100000;  // past the budget: this test is about the budget (the next one about stalling)
    ASSERT_FALSE(p.maxIterations.has_value());
    const std::string why = whyAHopelessSolveFails(std::make_shared<FireRelaxation>(p, "fire"));
    EXPECT_NE(why.find("after 1000000 FIRE steps"), std::string::npos) << why;
}

// A solve stuck at its round-off floor ends after the stall window, long before the budget, with an error
// that says so (and how far it got).
TEST(Fire, AStalledSolveEndsAfterTheStallWindow) {
    EXPECT_EQ(FireRelaxation::kLimits.stallWindow(6512), 20000);
    EXPECT_EQ(FireRelaxation::kLimits.stallWindow(39914), 79828);
    FireRelaxation::Params p;
    p.tol = 1e-300;
    ASSERT_FALSE(p.stallWindow.has_value());
    const std::string why = whyAHopelessSolveFails(std::make_shared<FireRelaxation>(p, "fire"));
    EXPECT_NE(why.find("no progress in the last 20000 FIRE steps"), std::string::npos) << why;
    // It names the floor it reached: a residual far above tol = 1e-300, far below any tol a user asks for.
    const std::string lowestTag = "the lowest |r|_inf/f_mean reached was ";
    const std::size_t low = why.find(lowestTag);
    ASSERT_NE(low, std::string::npos) << why;
    const double lowest = std::stod(why.substr(low + lowestTag.size()));
    EXPECT_GT(lowest, 1e-300) << why;
    EXPECT_LT(lowest, 1e-9) << why;
    const std::size_t at = why.find("stopped after ");
    ASSERT_NE(at, std::string::npos) << why;
    const long steps = std::stol(why.substr(at + 14));
    EXPECT_GE(steps, 20000);
    EXPECT_LT(steps, 100000) << "the floor is reached within a few hundred steps";
}

TEST(Fire, ProgressIsANewEnergyLowOrAHalvedResidual) {
    ProgressWatch falling(100);
    for (long k = 0; k < 1000; ++k) ASSERT_FALSE(falling.stalled(k, 1.0 - 1e-6 * k, 1.0)) << k;
    ProgressWatch flat(100);
    long stalledAt = -1;
    for (long k = 0; k < 1000 && stalledAt < 0; ++k)
        if (flat.stalled(k, 1.0, 1.0 + 0.1 * (k % 7))) stalledAt = k;  // residual noise that never halves
    EXPECT_EQ(stalledAt, 100);
    ProgressWatch converging(100);  // energy at its floor, residual falling a decade per 300 iterations
    for (long k = 0; k < 3000; ++k) ASSERT_FALSE(converging.stalled(k, 1.0, std::pow(10.0, -k / 300.0))) << k;
    // The lowest residual is kept whether or not it counted as progress.
    ProgressWatch noisy(100);
    for (double r : {1.0, 0.7, 0.9, 0.6, 0.8}) noisy.stalled(0, 1.0, r);
    EXPECT_EQ(noisy.bestResidual(), 0.6);
}

// Nothing touches: equilibrium at once, no FIRE step, unjammed.
TEST(Fire, LooseSpheresAreAnUnjammedEquilibrium) {
    Scene scene = makeScene(HertzElastic({10e9, 0.3}),
                            {{Eigen::Vector3d(0, 0, 1.5 * R), R}, {Eigen::Vector3d(0, 0, 4 * R), R}},
                            {lowerPunch(), upperPunch(6 * R)}, fire());
    scene.run(1);
    EXPECT_TRUE(scene.relaxation.converged);
    EXPECT_FALSE(scene.relaxation.jammed);
    EXPECT_EQ(scene.relaxation.iterations, 0);
}

TEST(Lbfgs, ConvergenceErrorOnATinyBudget) { expectBudgetError(lbfgs(1e-9, 2), "after 2 L-BFGS iterations"); }

// At a tolerance no arithmetic reaches, L-BFGS ends with a clear error, by its stall window or by its
// line search finding nothing downhill at the round-off floor, never by running out the budget.
TEST(Lbfgs, AHopelessToleranceEndsEarlyWithAClearError) {
    EXPECT_EQ(LbfgsRelaxation::kLimits.budget(50000), 1250000);
    EXPECT_EQ(LbfgsRelaxation::kLimits.stallWindow(6512), 20000);
    const std::string why = whyAHopelessSolveFails(lbfgs(1e-300, 200000));
    EXPECT_TRUE(why.find("no progress in the last 20000 L-BFGS iterations") != std::string::npos ||
                why.find("found no downhill step") != std::string::npos)
        << why;
    EXPECT_EQ(why.find("after 200000"), std::string::npos) << why;
}

TEST(Lbfgs, InputErrorWithoutColliderOrWithBadParameters) {
    expectInputErrorWithoutCollider(lbfgs());
    LbfgsRelaxation::Params p;
    p.memory = 0;
    EXPECT_THROW(LbfgsRelaxation(p, ""), InputError);
    p = {};
    p.armijo = 0.7;
    EXPECT_THROW(LbfgsRelaxation(p, ""), InputError);
    p = {};
    p.maxIterations = 0;
    EXPECT_THROW(LbfgsRelaxation(p, ""), InputError);
    p = {};
    p.stallWindow = 0;
    EXPECT_THROW(LbfgsRelaxation(p, ""), InputError);
}

TEST(GradientFlow, ConvergenceErrorOnATinyBudget) {
    expectBudgetError(flow(1e-9, 2), "after 2 gradient-flow steps");
}

TEST(GradientFlow, InputErrorWithoutColliderOrWithBadParameters) {
    expectInputErrorWithoutCollider(flow());
    EXPECT_EQ(GradientFlowRelaxation::kLimits.budget(6512), 2000000);
    EXPECT_EQ(GradientFlowRelaxation::kLimits.budget(40000), 10000000);
    GradientFlowRelaxation::Params p;
    p.dtScale = 1.5;  // past explicit Euler's stability edge
    EXPECT_THROW(GradientFlowRelaxation(p, ""), InputError);
    p = {};
    p.maxStep = 0.0;
    EXPECT_THROW(GradientFlowRelaxation(p, ""), InputError);
    p = {};
    p.stiffnessEvery = 0;
    EXPECT_THROW(GradientFlowRelaxation(p, ""), InputError);
}
