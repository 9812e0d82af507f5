// PunchController (SPEC 4): the punch moves by its increment, the affine predictor maps z, the last
// increment is clipped to hit the density target exactly, the run stops when a target is reached.
#include <gtest/gtest.h>

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/loading/DieMeasures.hpp"
#include "pkg/loading/PunchController.hpp"
#include "pkg/relax/NewtonRelaxation.hpp"
#include "pkg/topology/NeighbourCollider.hpp"

#include <cmath>
#include <memory>
#include <vector>

using namespace compacta;

namespace {

constexpr double R = 1.0 / 4096.0;
constexpr double RD = 5.0 * R;
constexpr double H0 = 10.0 * R;

Scene dieScene(std::vector<Sphere> spheres, double lowerZ = 0.0, double upperZ = H0, bool withDie = true) {
    Scene s;
    s.spheres = std::move(spheres);
    s.walls.push_back({"lower_punch", Plane{Eigen::Vector3d(0, 0, lowerZ), Eigen::Vector3d::UnitZ()}});
    s.walls.push_back({"upper_punch", Plane{Eigen::Vector3d(0, 0, upperZ), -Eigen::Vector3d::UnitZ()}});
    if (withDie) s.walls.push_back({"die", Cylinder{{0.0, 0.0}, RD}});
    return s;
}

std::vector<Sphere> fewSpheres() {
    return {{Eigen::Vector3d(0, 0, 1.5 * R), R}, {Eigen::Vector3d(2 * R, 0.5 * R, 4 * R), R},
            {Eigen::Vector3d(-R, -2 * R, 8.5 * R), R}};
}

double upperZ(const Scene& s) { return std::get<Plane>(s.walls[1].shape).point.z(); }
double lowerZ(const Scene& s) { return std::get<Plane>(s.walls[0].shape).point.z(); }

PunchController::Params byStep(double step) {
    PunchController::Params p;
    p.step = step;
    return p;
}

// The default schedule: 1e-3 per step through jamming, 1.6e-2 nominal (the Params' defaults).
PunchController::Params fineSchedule() { return PunchController::Params{}; }

// Every step the nominal strain increment: no jamming schedule.
PunchController::Params byStrain(double strain) {
    PunchController::Params p;
    p.strainIncrement = strain;
    p.jammingIncrement = 0.0;
    return p;
}

// A solver stand-in that fails its first `failures` solves, as a step at the jamming point does.
class FailsFirst final : public Engine {
public:
    explicit FailsFirst(int failures) : Engine("fails"), failures_(failures) {}
    void run(Scene& scene) override {
        if (failures_-- > 0) throw ConvergenceError(scene.step(), 1.0, "not converged (stand-in)");
    }
    const char* typeName() const override { return "FailsFirst"; }
private:
    int failures_;
};

class Counter final : public Engine {
public:
    using Engine::Engine;
    void run(Scene&) override { ++runs; }
    const char* typeName() const override { return "Counter"; }
    int runs = 0;
};

}  // namespace

TEST(PunchController, MovesTheUpperPunchByItsStepAndMapsZAffinely) {
    Scene scene = dieScene(fewSpheres());
    const std::vector<Sphere> before = scene.spheres;
    const double step = 0.1 * R;
    PunchController punch(byStep(step));
    punch.run(scene);
    EXPECT_DOUBLE_EQ(upperZ(scene), H0 - step);
    EXPECT_EQ(lowerZ(scene), 0.0);
    const double ratio = (H0 - step) / H0;
    for (std::size_t i = 0; i < before.size(); ++i) {
        EXPECT_NEAR(scene.spheres[i].position.z(), before[i].position.z() * ratio, 1e-15 * H0);
        EXPECT_EQ(scene.spheres[i].position.head<2>(), before[i].position.head<2>());  // x, y untouched
    }
    punch.run(scene);
    EXPECT_NEAR(upperZ(scene), H0 - 2 * step, 1e-15 * H0);
    EXPECT_FALSE(punch.done());
}

TEST(PunchController, WithoutThePredictorParticlesStay) {
    Scene scene = dieScene(fewSpheres());
    const std::vector<Sphere> before = scene.spheres;
    PunchController::Params p = byStep(0.2 * R);
    p.affinePredictor = false;
    PunchController(p).run(scene);
    EXPECT_DOUBLE_EQ(upperZ(scene), H0 - 0.2 * R);
    for (std::size_t i = 0; i < before.size(); ++i) EXPECT_EQ(scene.spheres[i].position, before[i].position);
}

TEST(PunchController, DoubleEndedMovesBothPunchesByHalf) {
    const double z0 = 1.0 * R;  // a lower punch off z = 0 exercises the predictor's origin
    Scene scene = dieScene(fewSpheres(), z0, z0 + H0);
    for (Sphere& s : scene.spheres) s.position.z() += z0;
    const std::vector<Sphere> before = scene.spheres;
    PunchController::Params p = byStep(0.4 * R);
    p.doubleEnded = true;
    PunchController(p).run(scene);
    EXPECT_DOUBLE_EQ(lowerZ(scene), z0 + 0.2 * R);
    EXPECT_DOUBLE_EQ(upperZ(scene), z0 + H0 - 0.2 * R);
    const double ratio = (H0 - 0.4 * R) / H0;
    for (std::size_t i = 0; i < before.size(); ++i)
        EXPECT_NEAR(scene.spheres[i].position.z(), z0 + 0.2 * R + (before[i].position.z() - z0) * ratio, 1e-15 * H0);
    // The mid-plane stays put.
    EXPECT_NEAR(0.5 * (lowerZ(scene) + upperZ(scene)), z0 + 0.5 * H0, 1e-15 * H0);
}

TEST(PunchController, StrainShrinksTheGapGeometrically) {
    Scene scene = dieScene(fewSpheres());
    PunchController punch(byStrain(0.01));
    for (int k = 0; k < 5; ++k) punch.run(scene);
    EXPECT_NEAR(upperZ(scene) - lowerZ(scene), H0 * std::pow(0.99, 5), 1e-14 * H0);
}

// The step's contact resolution (what the solvers count as unjammed) is the fraction of its log strain.
TEST(PunchController, SetsTheContactResolutionFromItsIncrement) {
    Scene scene = dieScene(fewSpheres());
    PunchController::Params p = byStrain(0.01);
    PunchController punch(p);
    punch.run(scene);
    EXPECT_DOUBLE_EQ(scene.contactResolution, p.unjammedFraction * std::log(1.0 / 0.99));
    EXPECT_EQ(p.unjammedFraction, 0.05);
    p.unjammedFraction = 0.0;
    PunchController without(p);
    without.run(scene);
    EXPECT_EQ(scene.contactResolution, 0.0);
}

TEST(PunchController, LastIncrementIsClippedToTheDensityTargetAndTheRunStops) {
    Scene scene = dieScene(fewSpheres());
    const double step = 0.5 * R, gapAtTarget = H0 - 3.5 * step;
    const double target = solidVolume(scene) / (M_PI * RD * RD * gapAtTarget);
    // The target is what SPEC 4 calls the relative density: N (4/3) pi R^3 / (pi R_D^2 H).
    EXPECT_NEAR(target, 3.0 * 4.0 / 3.0 * R * R * R / (RD * RD * gapAtTarget), 1e-14);
    PunchController::Params p = byStep(step);
    p.targetDensity = target;
    auto punch = std::make_shared<PunchController>(p, "punch");
    auto after = std::make_shared<Counter>("after");
    scene.engines = {punch, after};
    scene.run(100);
    EXPECT_TRUE(punch->done());
    // Three full steps and one half step; the fifth pass found the target and stopped before "after" ran.
    EXPECT_EQ(scene.step(), 4);
    EXPECT_EQ(after->runs, 4);
    EXPECT_NEAR(upperZ(scene) - lowerZ(scene), gapAtTarget, 1e-14 * H0);
    EXPECT_NEAR(measureDie(scene).density, target, 1e-12 * target);
    EXPECT_TRUE(punch->targetReached(scene));
    // Running again does not move the punch past the target.
    const double z = upperZ(scene);
    scene.run(10);
    EXPECT_EQ(upperZ(scene), z);
    EXPECT_EQ(scene.step(), 4);
}

TEST(PunchController, TargetPressureStopsAtTheFirstStateAboveIt) {
    // One sphere on the axis, touching both punches at the start; per step the gap closes by `step`.
    const double step = 1e-3 * R;
    Scene scene = dieScene({{Eigen::Vector3d(0, 0, R), R}}, 0.0, 2.0 * R);
    scene.contactModel = ContactModel{StorakersPlastic({245e9, 5.0}), false};
    const PowerLaw law = contactModelOf(scene).pair(R, R);
    // Pressure after k steps: F(k step) / (pi R_D^2) (the sphere sits in the middle, 2 delta = k step).
    auto sigma = [&](int k) { return law.force(k * step) / (M_PI * RD * RD); };
    const double target = 0.5 * (sigma(3) + sigma(4));
    PunchController::Params p = byStep(step);
    p.targetPressure = target;
    auto punch = std::make_shared<PunchController>(p, "punch");
    scene.engines = {punch, std::make_shared<NeighbourCollider>(NeighbourCollider::Params{}),
                     std::make_shared<NewtonRelaxation>(NewtonRelaxation::Params{})};
    scene.run(100);
    EXPECT_TRUE(punch->done());
    EXPECT_EQ(scene.step(), 4);
    EXPECT_NEAR(upperZ(scene), 2.0 * R - 4 * step, 1e-14 * R);
    const DieMeasures m = measureDie(scene);
    EXPECT_GE(m.sigmaUpper, target);
    EXPECT_NEAR(m.sigmaUpper, sigma(4), 1e-7 * sigma(4));
    EXPECT_NEAR(m.sigmaLower, sigma(4), 1e-7 * sigma(4));
}

TEST(PunchController, JammingScheduleKeepsTheFineIncrementThroughTheSpanThenDoublesBack) {
    Scene scene = dieScene(fewSpheres());
    PunchController::Params p;
    p.strainIncrement = 0.016;
    p.jammingIncrement = 0.001;
    // The three spheres' density grows by ~1.6e-5 per fine step from ~0.016: the span lasts a few steps.
    p.jammingSpan = 4e-5;
    p.jammingRamp = 2.0;
    PunchController punch(p);
    // The strain of each run, from the gap before and after it.
    auto strainOfStep = [&] {
        const double before = upperZ(scene) - lowerZ(scene);
        punch.run(scene);
        return 1.0 - (upperZ(scene) - lowerZ(scene)) / before;
    };
    EXPECT_TRUE(punch.inJammingSchedule());
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(strainOfStep(), 0.001, 1e-12);  // unjammed: fine
    scene.relaxation.jammed = true;
    const double jammedAt = measureDie(scene).density;
    EXPECT_NEAR(strainOfStep(), 0.001, 1e-12);
    scene.relaxation.jammed = false;  // an unjammed state restarts the span
    EXPECT_NEAR(strainOfStep(), 0.001, 1e-12);
    scene.relaxation.jammed = true;
    const double restartedAt = measureDie(scene).density;
    EXPECT_LT(jammedAt, restartedAt);
    // Fine steps while the state the punch starts from is jammed over less than the span since the restart
    // (not since jammedAt, which the unjammed state reset).
    int fineSteps = 0;
    while (measureDie(scene).density < restartedAt + p.jammingSpan && fineSteps < 100) {
        EXPECT_TRUE(punch.inJammingSchedule());
        EXPECT_NEAR(strainOfStep(), 0.001, 1e-12);
        ++fineSteps;
    }
    EXPECT_GE(fineSteps, 2);
    // From the first state past the span the increment doubles each step, up to the nominal one.
    for (double expected : {0.002, 0.004, 0.008, 0.016, 0.016}) {
        EXPECT_NEAR(strainOfStep(), expected, 1e-12);
        EXPECT_FALSE(punch.inJammingSchedule());
    }
    // A state that is unjammed again takes the fine increment, and the ramp starts over.
    scene.relaxation.jammed = false;
    EXPECT_NEAR(strainOfStep(), 0.001, 1e-12);
    EXPECT_TRUE(punch.inJammingSchedule());
}

// The default schedule has no span: from the first jammed state the increment grows by 10^(1/10) per jammed step
// (ten states per decade of rho - rho_c) to the nominal one, and an unjammed state returns to the fine one.
TEST(PunchController, TheDefaultScheduleGrowsTheIncrementTenfoldPerTenJammedSteps) {
    Scene scene = dieScene(fewSpheres());
    PunchController::Params p;
    p.strainIncrement = 0.016;
    p.jammingIncrement = 0.001;
    EXPECT_EQ(p.jammingSpan, 0.0);
    PunchController punch(p);
    auto strainOfStep = [&] {
        const double before = upperZ(scene) - lowerZ(scene);
        punch.run(scene);
        return 1.0 - (upperZ(scene) - lowerZ(scene)) / before;
    };
    EXPECT_NEAR(strainOfStep(), 0.001, 1e-12);
    scene.relaxation.jammed = true;
    for (int k = 1; k <= 12; ++k)  // 1e-3 x 10^(k/10) of the gap, up to the nominal 0.016
        EXPECT_NEAR(strainOfStep(), std::min(1e-3 * std::pow(10.0, k / 10.0), 0.016), 1e-12) << k;
    EXPECT_NEAR(strainOfStep(), 0.016, 1e-12);
    scene.relaxation.jammed = false;
    EXPECT_NEAR(strainOfStep(), 0.001, 1e-12);
}

TEST(PunchController, AFineStepThatFailsTwiceIsRetriedAtTheNominalIncrementAndEndsTheSchedule) {
    Scene scene = dieScene(fewSpheres());
    const PunchController::Params p = fineSchedule();
    PunchController punch(p);
    const std::vector<Wall> wallsBefore = scene.walls;
    const std::vector<Sphere> spheresBefore = scene.spheres;
    // One attempt of the step from the same start, as Scene::advance retries it: the strain it took.
    auto attempt = [&] {
        scene.walls = wallsBefore;
        scene.spheres = spheresBefore;
        punch.run(scene);
        return 1.0 - (upperZ(scene) - lowerZ(scene)) / H0;
    };
    const double startDensity = measureDie(scene).density;
    EXPECT_NEAR(attempt(), 0.001, 1e-12);
    ASSERT_TRUE(punch.refine());  // the first failure: half the fine increment, still the schedule
    EXPECT_TRUE(punch.inJammingSchedule());
    EXPECT_NEAR(attempt(), 0.0005, 1e-12);
    EXPECT_EQ(punch.scheduleCutAt(), 0.0);
    ASSERT_TRUE(punch.refine());  // the second: the nominal increment, and the schedule is over
    EXPECT_FALSE(punch.inJammingSchedule());
    EXPECT_EQ(punch.refinement(), 1.0);
    EXPECT_DOUBLE_EQ(punch.scheduleCutAt(), startDensity);
    EXPECT_NEAR(attempt(), 0.016, 1e-12);
    ASSERT_TRUE(punch.refine());  // past it the ladder halves the nominal increment
    EXPECT_NEAR(attempt(), 0.008, 1e-12);
    // The next step starts from the nominal increment: the schedule does not come back.
    const double before = upperZ(scene) - lowerZ(scene);
    punch.run(scene);
    EXPECT_NEAR(1.0 - (upperZ(scene) - lowerZ(scene)) / before, 0.016, 1e-12);
    EXPECT_FALSE(punch.inJammingSchedule());
}

TEST(PunchController, TheSceneTakesTheNominalStepAfterTwoFailedFineOnes) {
    Scene scene = dieScene(fewSpheres());
    const PunchController::Params p = fineSchedule();
    auto punch = std::make_shared<PunchController>(p);
    scene.engines = {punch, std::make_shared<FailsFirst>(2)};
    ASSERT_TRUE(scene.advance());
    EXPECT_EQ(scene.stepRetries, 2);
    EXPECT_NEAR(upperZ(scene) - lowerZ(scene), H0 * (1.0 - 0.016), 1e-14 * H0);
    EXPECT_FALSE(punch->inJammingSchedule());
    EXPECT_GT(punch->scheduleCutAt(), 0.0);
}

TEST(PunchController, ReplayedRetriesCutTheScheduleWhereTheRunDid) {
    const PunchController::Params p = fineSchedule();
    PunchController once(p);
    once.replay(0.55, {0.5505, 0.551}, {0, 0}, {1, 0});  // one retry: half, then the schedule goes on
    EXPECT_TRUE(once.inJammingSchedule());
    PunchController twice(p);
    twice.replay(0.55, {0.5505, 0.56}, {0, 1}, {0, 2});  // two retries in step 2, which started at 0.5505
    EXPECT_FALSE(twice.inJammingSchedule());
    EXPECT_DOUBLE_EQ(twice.scheduleCutAt(), 0.5505);
    EXPECT_EQ(twice.refinement(), 1.0);
}

TEST(PunchController, AJammingScheduleFromADensityTakesNominalStepsBelowIt) {
    Scene scene = dieScene(fewSpheres());
    PunchController::Params p;
    p.strainIncrement = 0.016;
    p.jammingIncrement = 0.001;
    const double rho0 = measureDie(scene).density;
    p.jammingFrom = rho0 * 1.05;  // three nominal steps of 1.6 % reach it
    PunchController punch(p);
    EXPECT_FALSE(punch.inJammingSchedule());
    int nominalSteps = 0;
    while (measureDie(scene).density < p.jammingFrom && nominalSteps < 10) {
        const double before = upperZ(scene) - lowerZ(scene);
        punch.run(scene);
        EXPECT_NEAR(1.0 - (upperZ(scene) - lowerZ(scene)) / before, 0.016, 1e-12);
        ++nominalSteps;
    }
    EXPECT_EQ(nominalSteps, 4);  // the density grows by 1/0.984 a step: 1.0496 after three, 1.0667 after four
    const double before = upperZ(scene) - lowerZ(scene);
    punch.run(scene);
    EXPECT_TRUE(punch.inJammingSchedule());
    EXPECT_NEAR(1.0 - (upperZ(scene) - lowerZ(scene)) / before, 0.001, 1e-12);
}

TEST(PunchController, WithoutAJammingScheduleEveryStepIsNominal) {
    Scene scene = dieScene(fewSpheres());
    PunchController punch(byStrain(0.016));
    EXPECT_FALSE(punch.inJammingSchedule());
    punch.run(scene);
    EXPECT_NEAR(upperZ(scene) - lowerZ(scene), H0 * (1.0 - 0.016), 1e-14 * H0);
}

TEST(PunchController, BadParametersThrowInputError) {
    auto bad = [](PunchController::Params p) { EXPECT_THROW(PunchController(p, ""), InputError); };
    // The defaults are the reference path's: the 1.6e-2 strain increment with the 1e-3 jamming schedule.
    PunchController::Params defaults;
    EXPECT_EQ(defaults.strainIncrement, 0.016);
    EXPECT_EQ(defaults.jammingIncrement, 1e-3);
    EXPECT_TRUE(PunchController(defaults, "").inJammingSchedule());
    // A fixed step replaces the strain increment and the schedule.
    EXPECT_FALSE(PunchController(byStep(1e-6), "").inJammingSchedule());
    bad(byStep(-1e-6));
    bad(byStep(std::nan("")));
    bad(byStep(INFINITY));
    PunchController::Params strain;
    strain.strainIncrement = 0.5;
    bad(strain);
    strain.strainIncrement = 0.0;
    bad(strain);
    strain.strainIncrement = -0.1;
    bad(strain);
    for (double rho : {-0.1, 2.0, std::nan("")}) {
        PunchController::Params p = byStep(1e-6);
        p.targetDensity = rho;
        bad(p);
    }
    for (double sigma : {-1.0, double(INFINITY), std::nan("")}) {
        PunchController::Params p = byStep(1e-6);
        p.targetPressure = sigma;
        bad(p);
    }
    for (double j : {-1e-3, 0.5, std::nan("")}) {
        PunchController::Params p = byStep(1e-6);
        p.jammingIncrement = j;
        bad(p);
    }
    for (double from : {-0.1, 2.0, std::nan("")}) {
        PunchController::Params p = byStep(1e-6);
        p.jammingIncrement = 1e-3;
        p.jammingFrom = from;
        bad(p);
    }
    for (double span : {-0.01, double(INFINITY), std::nan("")}) {
        PunchController::Params p = byStep(1e-6);
        p.jammingIncrement = 1e-3;
        p.jammingSpan = span;
        bad(p);
    }
    EXPECT_NO_THROW(PunchController(byStep(1e-6), ""));
}

TEST(PunchController, SceneErrorsThrowInputError) {
    // No punches.
    Scene noPunch;
    noPunch.spheres = fewSpheres();
    EXPECT_THROW(PunchController(byStep(R)).run(noPunch), InputError);
    // A density target needs the die to measure density.
    Scene noDie = dieScene(fewSpheres(), 0.0, H0, false);
    PunchController::Params p = byStep(R);
    p.targetDensity = 0.5;
    EXPECT_THROW(PunchController(p).run(noDie), InputError);
    // So does the jamming schedule, which follows the density.
    EXPECT_THROW(PunchController(fineSchedule()).run(noDie), InputError);
    // Without a target, no die is needed.
    EXPECT_NO_THROW(PunchController(byStep(R)).run(noDie));
    // An increment that closes the die.
    Scene scene = dieScene(fewSpheres());
    EXPECT_THROW(PunchController(byStep(H0)).run(scene), InputError);
    EXPECT_EQ(upperZ(scene), H0);  // and nothing moved
}
