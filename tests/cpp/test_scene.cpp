// The engine loop of core/: Trigger, engine list order, run / runUntil / requestStop, engine(label).
#include <gtest/gtest.h>

#include "core/Errors.hpp"
#include "core/Scene.hpp"

#include <memory>
#include <string>
#include <vector>

using namespace compacta;

namespace {

// Appends "label@step" to a shared log each time it runs; optionally asks the scene to stop at a step.
class LoggingEngine final : public Engine {
public:
    LoggingEngine(std::string label, std::vector<std::string>& log, Trigger when = Trigger::always(),
                  long stopAt = -1)
        : Engine(std::move(label), when), log_(log), stopAt_(stopAt) {}
    void run(Scene& scene) override {
        ++runs;
        log_.push_back(label + "@" + std::to_string(scene.step()));
        if (scene.step() == stopAt_) scene.requestStop();
    }
    const char* typeName() const override { return "LoggingEngine"; }
    int runs = 0;

private:
    std::vector<std::string>& log_;
    long stopAt_;
};

class OtherEngine final : public Engine {
public:
    using Engine::Engine;
    void run(Scene&) override {}
    const char* typeName() const override { return "OtherEngine"; }
};

}  // namespace

TEST(Trigger, AlwaysEveryAndPhase) {
    const Trigger always = Trigger::always();
    for (long s = 0; s < 10; ++s) EXPECT_TRUE(always(s));
    const Trigger every3 = Trigger::every(3);
    std::vector<long> fired;
    for (long s = 0; s < 10; ++s)
        if (every3(s)) fired.push_back(s);
    EXPECT_EQ(fired, (std::vector<long>{0, 3, 6, 9}));
    const Trigger phased = Trigger::every(4, 2);
    fired.clear();
    for (long s = 0; s < 12; ++s)
        if (phased(s)) fired.push_back(s);
    EXPECT_EQ(fired, (std::vector<long>{2, 6, 10}));
    EXPECT_EQ(phased.period(), 4);
    EXPECT_EQ(phased.phase(), 2);
    // A non-positive period never fires (and never divides by zero).
    for (long s = 0; s < 5; ++s) {
        EXPECT_FALSE(Trigger::every(0)(s));
        EXPECT_FALSE(Trigger::every(-2)(s));
    }
}

TEST(Scene, RunsEnginesInListOrderEveryStep) {
    std::vector<std::string> log;
    Scene scene;
    scene.engines = {std::make_shared<LoggingEngine>("a", log), std::make_shared<LoggingEngine>("b", log),
                     std::make_shared<LoggingEngine>("c", log)};
    EXPECT_EQ(scene.step(), 0);
    scene.run(2);
    EXPECT_EQ(scene.step(), 2);
    EXPECT_EQ(log, (std::vector<std::string>{"a@0", "b@0", "c@0", "a@1", "b@1", "c@1"}));
    // Reordering the list reorders the pass.
    log.clear();
    std::swap(scene.engines[0], scene.engines[2]);
    EXPECT_TRUE(scene.advance());
    EXPECT_EQ(log, (std::vector<std::string>{"c@2", "b@2", "a@2"}));
    scene.run(0);
    EXPECT_EQ(scene.step(), 3);
}

TEST(Scene, TriggerDecidesWhichStepsAnEngineRuns) {
    std::vector<std::string> log;
    Scene scene;
    auto sparse = std::make_shared<LoggingEngine>("sparse", log, Trigger::every(3, 1));
    auto dense = std::make_shared<LoggingEngine>("dense", log);
    scene.engines = {dense, sparse};
    scene.run(8);
    EXPECT_EQ(dense->runs, 8);
    EXPECT_EQ(sparse->runs, 3);  // steps 1, 4, 7
    EXPECT_EQ(log[2], "sparse@1");
    EXPECT_EQ(log.back(), "sparse@7");
}

TEST(Scene, AnEngineOutOfTheListCostsNothing) {
    std::vector<std::string> log;
    Scene scene;
    auto kept = std::make_shared<LoggingEngine>("kept", log);
    auto removed = std::make_shared<LoggingEngine>("removed", log);
    scene.engines = {kept, removed};
    scene.run(2);
    scene.engines.erase(scene.engines.begin() + 1);
    scene.run(3);
    EXPECT_EQ(kept->runs, 5);
    EXPECT_EQ(removed->runs, 2);
    EXPECT_EQ(scene.engine("removed"), nullptr);
    // An empty list still counts steps.
    scene.engines.clear();
    scene.run(4);
    EXPECT_EQ(scene.step(), 9);
}

TEST(Scene, RequestStopEndsThePassBeforeTheStepCounts) {
    std::vector<std::string> log;
    Scene scene;
    auto first = std::make_shared<LoggingEngine>("first", log, Trigger::always(), /*stopAt=*/2);
    auto second = std::make_shared<LoggingEngine>("second", log);
    scene.engines = {first, second};
    scene.run(100);
    // Steps 0 and 1 ran fully; at step 2 the first engine stopped the run before the second saw the step.
    EXPECT_EQ(scene.step(), 2);
    EXPECT_EQ(first->runs, 3);
    EXPECT_EQ(second->runs, 2);
    EXPECT_EQ(log.back(), "first@2");
    EXPECT_TRUE(scene.stopRequested());
    // The request is cleared by the next pass: the run continues if the engine no longer asks.
    scene.engines = {second};
    EXPECT_TRUE(scene.advance());
    EXPECT_FALSE(scene.stopRequested());
    EXPECT_EQ(scene.step(), 3);
}

TEST(Scene, RunUntilChecksThePredicateBeforeEachStep) {
    std::vector<std::string> log;
    Scene scene;
    auto e = std::make_shared<LoggingEngine>("e", log);
    scene.engines = {e};
    // Already true: nothing runs.
    EXPECT_EQ(scene.runUntil([](const Scene&) { return true; }, 10), 0);
    EXPECT_EQ(e->runs, 0);
    // Stops when the predicate holds.
    EXPECT_EQ(scene.runUntil([](const Scene& s) { return s.step() >= 4; }, 100), 4);
    EXPECT_EQ(scene.step(), 4);
    // maxSteps bounds the run.
    EXPECT_EQ(scene.runUntil([](const Scene&) { return false; }, 3), 3);
    EXPECT_EQ(scene.step(), 7);
    // A stop request ends it too, and the stopped pass does not count.
    scene.engines = {std::make_shared<LoggingEngine>("stopper", log, Trigger::always(), 9)};
    EXPECT_EQ(scene.runUntil([](const Scene&) { return false; }, 100), 2);
    EXPECT_EQ(scene.step(), 9);
}

TEST(Scene, NegativeStepCountsAreInputErrors) {
    Scene scene;
    EXPECT_THROW(scene.run(-1), InputError);
    EXPECT_THROW(scene.runUntil([](const Scene&) { return false; }, -1), InputError);
    EXPECT_EQ(scene.step(), 0);
}

TEST(Scene, EngineByLabelAndByType) {
    std::vector<std::string> log;
    Scene scene;
    auto punch = std::make_shared<LoggingEngine>("punch", log);
    auto other = std::make_shared<OtherEngine>("other");
    auto unlabelled = std::make_shared<OtherEngine>();
    scene.engines = {punch, other, unlabelled};
    EXPECT_EQ(scene.engine("punch"), punch.get());
    EXPECT_EQ(scene.engine("other"), other.get());
    EXPECT_EQ(scene.engine("missing"), nullptr);
    EXPECT_EQ(scene.findEngine<OtherEngine>(), other.get());  // the first of that type
    EXPECT_EQ(scene.findEngine<LoggingEngine>(), punch.get());
    EXPECT_STREQ(scene.engine("punch")->typeName(), "LoggingEngine");
    Scene empty;
    EXPECT_EQ(empty.findEngine<OtherEngine>(), nullptr);
    EXPECT_EQ(empty.engine(""), nullptr);
}

TEST(Scene, AnEngineRunsInOneSceneOnly) {
    // Engines keep state (a finished punch, an open file): a second scene must not inherit it silently.
    std::vector<std::string> log;
    Scene first, second;
    auto engine = std::make_shared<LoggingEngine>("shared", log);
    first.engines = {engine};
    first.run(1);
    second.engines = {engine};
    EXPECT_THROW(second.run(1), InputError);
    EXPECT_EQ(engine->runs, 1);
    first.run(1);  // its own scene still runs it
    EXPECT_EQ(engine->runs, 2);
}

TEST(Scene, TwoScenesShareNothing) {
    std::vector<std::string> log;
    Scene a, b;
    a.engines = {std::make_shared<LoggingEngine>("x", log)};
    a.spheres.push_back({Eigen::Vector3d::Zero(), 1.0});
    a.run(3);
    EXPECT_EQ(b.step(), 0);
    EXPECT_TRUE(b.spheres.empty());
    EXPECT_EQ(b.contactsStep, -1);
}
