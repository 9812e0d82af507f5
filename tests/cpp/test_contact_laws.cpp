// Contact laws of SPEC 2, LAMMPS style: one reference table per law, run by one generic parametrized test.
// Expected values are written out here from the SPEC formulas (n_H, n_P, k, c^2), independently of
// pkg/contact, plus a literal force per row computed by hand (Python, double precision) from the same
// formulas, so a change of convention in the code and in the test helpers at once still fails.
#include <gtest/gtest.h>

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"

#include <cmath>
#include <map>
#include <string>
#include <vector>

using namespace compacta;

namespace {

// ---- SPEC 2 written out independently -------------------------------------------------------------
double specK(double m) { return 3.0 * std::pow(6.0, -1.0 / m); }
double specC2(double m) { return 1.43 * std::exp(-0.97 / m); }

// Hertz, identical spheres: F = n_H gamma^(3/2), n_H = E (2R)^(1/2) / (3 (1 - nu^2)), a^2 = R gamma / 2.
double hertzForce(double E, double nu, double R, double gamma) {
    const double nH = E * std::sqrt(2.0 * R) / (3.0 * (1.0 - nu * nu));
    return nH * std::pow(gamma, 1.5);
}
// Storakers, identical spheres: F = n_P (c^2 R gamma)^(1 + 1/(2m)), n_P = pi k R^(-1/m) kappa, a^2 = c^2 R gamma.
double storakersForce(double kappa, double m, double R, double gamma) {
    const double nP = M_PI * specK(m) * std::pow(R, -1.0 / m) * kappa;
    return nP * std::pow(specC2(m) * R * gamma, 1.0 + 1.0 / (2.0 * m));
}

struct LawRow {
    std::string name;
    ContactLaw law;
    double radius;           // [m]
    double exponent;         // p
    double areaFactor;       // a^2 = A gamma for identical spheres [m]
    double forceAtRef;       // [N] literal F at gamma = 1e-3 R (hand-computed)
    // F(gamma) for identical spheres by the SPEC formula.
    double (*formula)(const LawRow&, double gamma);
    double p1, p2;           // E, nu  or  kappa, m
};

double hertzRowForce(const LawRow& r, double g) { return hertzForce(r.p1, r.p2, r.radius, g); }
double storakersRowForce(const LawRow& r, double g) { return storakersForce(r.p1, r.p2, r.radius, g); }

LawRow hertzRow(double E, double nu, double R, double forceAtRef) {
    return {"hertz_E" + std::to_string(int(E / 1e9)) + "GPa_nu" + std::to_string(int(std::round(nu * 100))),
            HertzElastic({E, nu}), R, 1.5, 0.5 * R, forceAtRef, &hertzRowForce, E, nu};
}

LawRow storakersRow(double m, double forceAtRef) {
    const double kappa = 245e9, R = 220e-6;
    return {"storakers_m" + std::to_string(int(m)), StorakersPlastic({kappa, m}), R, 1.0 + 1.0 / (2.0 * m),
            specC2(m) * R, forceAtRef, &storakersRowForce, kappa, m};
}

// The reference tables. Literal forces: Python floats from the SPEC formulas at gamma = 1e-3 R.
std::vector<LawRow> lawTable() {
    return {
        hertzRow(10e9, 0.3, 220e-6, 0.0079286219861531),
        hertzRow(210e9, 0.29, 125e-6, 0.05340537941675717),
        hertzRow(70e9, 0.0, 1e-3, 1.0434983894999017),
        hertzRow(1e9, 0.49, 50e-6, 4.904303148440124e-05),
        storakersRow(1, 0.235091489752064),
        storakersRow(2, 6.919679273413656),
        storakersRow(5, 46.86444974061706),
        storakersRow(17, 111.85856801186024),
    };
}

PowerLaw pairOf(const ContactLaw& law, double ri, double rj) {
    return std::visit([&](const auto& l) { return l.pair(ri, rj); }, law);
}

double relErr(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

class ContactLawTable : public ::testing::TestWithParam<LawRow> {};

// gtest prints a parameter in every test's description (ctest -N shows it): its name, not its bytes.
void PrintTo(const LawRow& c, std::ostream* os) { *os << c.name; }

}  // namespace

TEST_P(ContactLawTable, MatchesSpecFormulaAndHandValue) {
    const LawRow& row = GetParam();
    const PowerLaw law = pairOf(row.law, row.radius, row.radius);
    const double R = row.radius;
    EXPECT_NEAR(law.exponent, row.exponent, 1e-15);
    EXPECT_LT(relErr(law.areaFactor, row.areaFactor), 1e-13);
    EXPECT_LT(relErr(law.force(1e-3 * R), row.forceAtRef), 1e-12) << law.force(1e-3 * R);
    for (double g : {1e-7, 1e-5, 1e-3, 1e-2, 0.1, 0.4}) {
        const double gamma = g * R;
        EXPECT_LT(relErr(law.force(gamma), row.formula(row, gamma)), 1e-12) << "gamma/R = " << g;
    }
}

TEST_P(ContactLawTable, NoForceWithoutOverlapAndZeroStiffnessAtOnset) {
    const PowerLaw law = pairOf(GetParam().law, GetParam().radius, GetParam().radius);
    for (double g : {0.0, -1e-9, -1.0}) {
        EXPECT_EQ(law.force(g), 0.0);
        EXPECT_EQ(law.stiffness(g), 0.0);
        EXPECT_EQ(law.energy(g), 0.0);
        EXPECT_EQ(law.contactRadius(g), 0.0);
    }
    // F'(0) = 0 for every m: the stiffness vanishes continuously as the overlap closes, as gamma^(p - 1)
    // (slowly for large m: p - 1 = 1/(2m)).
    const double R = GetParam().radius, p = GetParam().exponent;
    for (double tiny : {1e-14, 1e-30, 1e-200}) {
        const double ratio = law.stiffness(tiny * R) / law.stiffness(1e-3 * R);
        EXPECT_GT(ratio, 0.0);
        EXPECT_LT(relErr(ratio, std::pow(tiny / 1e-3, p - 1.0)), 1e-10) << tiny;
    }
    EXPECT_LT(law.stiffness(1e-300 * R), 1e-8 * law.stiffness(1e-3 * R));
}

TEST_P(ContactLawTable, StiffnessAndEnergyConsistentWithForceByFiniteDifferences) {
    const PowerLaw law = pairOf(GetParam().law, GetParam().radius, GetParam().radius);
    const double R = GetParam().radius;
    for (double g : {1e-6, 1e-4, 1e-3, 1e-2, 0.2}) {
        const double gamma = g * R, h = 1e-5 * gamma;
        const double dF = (law.force(gamma + h) - law.force(gamma - h)) / (2.0 * h);
        const double dW = (law.energy(gamma + h) - law.energy(gamma - h)) / (2.0 * h);
        EXPECT_LT(relErr(law.stiffness(gamma), dF), 1e-7) << "gamma/R = " << g;
        EXPECT_LT(relErr(law.force(gamma), dW), 1e-7) << "gamma/R = " << g;
        double f, k;
        law.forceAndStiffness(gamma, f, k);
        EXPECT_LT(relErr(f, law.force(gamma)), 1e-14);
        EXPECT_LT(relErr(k, law.stiffness(gamma)), 1e-14);
    }
    // W = integral of F from 0: check the constant of integration too (trapezoid on a fine grid).
    const double top = 1e-2 * R;
    const int n = 20000;
    double integral = 0.0;
    for (int k = 0; k < n; ++k) {
        const double a = top * k / n, b = top * (k + 1) / n;
        integral += 0.5 * (b - a) * (law.force(a) + law.force(b));
    }
    EXPECT_LT(relErr(law.energy(top), integral), 1e-6);
}

TEST_P(ContactLawTable, ContactRadiusOfIdenticalSpheres) {
    const LawRow& row = GetParam();
    const PowerLaw law = pairOf(row.law, row.radius, row.radius);
    const double R = row.radius;
    for (double g : {1e-5, 1e-3, 0.1}) {
        const double gamma = g * R;
        const double a = law.contactRadius(gamma);
        if (std::holds_alternative<HertzElastic>(row.law)) {
            EXPECT_LT(relErr(a * a, R * gamma / 2.0), 1e-13);  // a^2 = R gamma / 2
        } else {
            const double m = row.p2, kappa = row.p1;
            EXPECT_LT(relErr(a * a, specC2(m) * R * gamma), 1e-13);  // a^2 = c^2 R gamma
            // F = pi a^2 k kappa (a/R)^(1/m): mean contact pressure times contact area.
            EXPECT_LT(relErr(law.force(gamma), M_PI * a * a * specK(m) * kappa * std::pow(a / R, 1.0 / m)), 1e-12);
        }
    }
}

TEST_P(ContactLawTable, WallLawIsThePairLawOfIdenticalSpheresAtTwiceDelta) {
    const LawRow& row = GetParam();
    const double R = row.radius;
    const ContactModel flat{row.law, false};
    const PowerLaw pair = pairOf(row.law, R, R);
    const Wall punch{"lower_punch", Plane{}};
    const Wall die{"die", Cylinder{{0.0, 0.0}, 45.5 * R / 2.0}};
    for (const Wall* w : {&punch, &die}) {
        const PowerLaw wall = flat.wall(R, *w);
        for (double d : {1e-5, 1e-3, 0.05}) {
            const double delta = d * R;
            EXPECT_LT(relErr(wall.force(2.0 * delta), pair.force(2.0 * delta)), 1e-14) << w->name;
            EXPECT_LT(relErr(wall.contactRadius(2.0 * delta), pair.contactRadius(2.0 * delta)), 1e-14);
            EXPECT_LT(relErr(wall.stiffness(2.0 * delta), pair.stiffness(2.0 * delta)), 1e-14);
        }
    }
    // Through evaluateContacts: the recorded wall contact carries F(2 delta) and keeps delta itself.
    Scene scene;
    scene.contactModel = flat;
    scene.walls.push_back(punch);
    const double delta = 2e-3 * R;
    scene.spheres.push_back({Eigen::Vector3d(0.0, 0.0, R - delta), R});
    scene.wallCandidates.push_back({0, 0});
    evaluateContacts(scene);
    ASSERT_EQ(scene.wallContacts.size(), 1u);
    EXPECT_LT(relErr(scene.wallContacts[0].delta, delta), 1e-10);
    EXPECT_LT(relErr(scene.wallContacts[0].force, row.formula(row, 2.0 * delta)), 1e-9);
    EXPECT_NEAR(scene.wallContacts[0].normal.z(), 1.0, 1e-15);
}

TEST_P(ContactLawTable, DieCurvatureRaisesTheEquivalentRadius) {
    const LawRow& row = GetParam();
    const double R = row.radius;
    for (double ratio : {45.5, 68.2, 80.0, 3.0}) {  // D/R of the presets, and a strongly curved die
        const double rD = ratio * R / 2.0;
        const double rE = R * std::sqrt(rD / (rD - R));
        const ContactModel curved{row.law, true};
        const Wall die{"die", Cylinder{{0.0, 0.0}, rD}};
        const PowerLaw wall = curved.wall(R, die);
        const PowerLaw expected = pairOf(row.law, rE, rE);
        EXPECT_LT(relErr(wall.coefficient, expected.coefficient), 1e-13) << "D/R = " << ratio;
        EXPECT_LT(relErr(wall.areaFactor, expected.areaFactor), 1e-13);
        // Higher equivalent radius means a stiffer wall for every law here.
        EXPECT_GT(wall.force(1e-3 * R), pairOf(row.law, R, R).force(1e-3 * R));
        // The punches stay flat.
        const PowerLaw punch = curved.wall(R, Wall{"upper_punch", Plane{}});
        EXPECT_EQ(punch.coefficient, pairOf(row.law, R, R).coefficient);
    }
    // At fixed overlap F scales as R^q for identical spheres: q = 1/2 (Hertz), 1 - 1/(2m) (Storakers).
    const bool hertz = std::holds_alternative<HertzElastic>(row.law);
    const double q = hertz ? 0.5 : 1.0 - 1.0 / (2.0 * row.p2);
    const double rD = 22.5 * R, rE = R * std::sqrt(rD / (rD - R));  // D/R = 45
    const double gain = ContactModel{row.law, true}.wall(R, Wall{"die", Cylinder{{0.0, 0.0}, rD}}).force(1e-3 * R) /
                        pairOf(row.law, R, R).force(1e-3 * R);
    EXPECT_LT(relErr(gain, std::pow(rE / R, q)), 1e-12);
    // SPEC's "1.1 % at D/R = 45" is the Hertz force gain (R_e / R)^(1/2); R_e itself is 2.3 % larger.
    EXPECT_NEAR(rE / R, 1.0230, 1e-4);
    if (hertz) {
        EXPECT_NEAR(gain, 1.0114, 1e-4);
    }
    // A die no wider than the particle cannot carry it.
    const ContactModel curved{row.law, true};
    EXPECT_THROW(curved.wall(R, Wall{"die", Cylinder{{0.0, 0.0}, R}}), InputError);
}

INSTANTIATE_TEST_SUITE_P(Laws, ContactLawTable, ::testing::ValuesIn(lawTable()),
                         [](const ::testing::TestParamInfo<LawRow>& info) { return info.param.name; });

// ---- checks of SPEC 2 that are not table rows ----------------------------------------------------

TEST(StorakersPlastic, KAndC2AtLinearHardening) {
    const StorakersPlastic law({245e9, 1.0});
    EXPECT_DOUBLE_EQ(law.k(), 0.5);
    EXPECT_NEAR(law.c2(), 0.542, 5e-4);
    EXPECT_NEAR(law.pair(1.0, 1.0).exponent, 1.5, 1e-15);
}

TEST(StorakersPlastic, LimitsAsMGoesToInfinity) {
    const StorakersPlastic law({245e9, 1e9});
    EXPECT_NEAR(law.k(), 3.0, 1e-8);
    EXPECT_NEAR(law.c2(), 1.43, 1e-8);
    const PowerLaw p = law.pair(1e-3, 1e-3);
    EXPECT_NEAR(p.exponent, 1.0, 1e-9);
    // Mean pressure F / (pi a^2) -> 3 kappa.
    const double gamma = 1e-6, a = p.contactRadius(gamma);
    EXPECT_NEAR(p.force(gamma) / (M_PI * a * a), 3.0 * 245e9, 3.0 * 245e9 * 1e-6);
    // The exponent runs from 3/2 (m = 1) down to about 1.03 (m = 17).
    EXPECT_NEAR(StorakersPlastic({245e9, 17.0}).pair(1.0, 1.0).exponent, 1.03, 1e-3);
    // k and c^2 grow monotonically with m.
    double kPrev = 0.0, cPrev = 0.0;
    for (double m : {1.0, 1.5, 2.0, 3.0, 5.0, 9.0, 17.0, 100.0}) {
        const StorakersPlastic l({245e9, m});
        EXPECT_GT(l.k(), kPrev);
        EXPECT_GT(l.c2(), cPrev);
        EXPECT_LT(l.k(), 3.0);
        EXPECT_LT(l.c2(), 1.43);
        kPrev = l.k();
        cPrev = l.c2();
    }
}

TEST(StorakersPlastic, GeneralPairFormReducesToIdenticalSpheres) {
    const double kappa = 245e9;
    for (double m : {1.0, 2.0, 5.0, 17.0}) {
        const StorakersPlastic law({kappa, m});
        const double ri = 220e-6, rj = 125e-6, rbar = ri * rj / (ri + rj), gamma = 2e-6;
        // a^2 = 2 c^2 Rbar gamma, F = pi k kappa a^2 (a / (2 Rbar))^(1/m).
        const double a2 = 2.0 * specC2(m) * rbar * gamma;
        const double f = M_PI * specK(m) * kappa * a2 * std::pow(std::sqrt(a2) / (2.0 * rbar), 1.0 / m);
        const PowerLaw p = law.pair(ri, rj);
        EXPECT_LT(relErr(p.force(gamma), f), 1e-12) << "m = " << m;
        EXPECT_LT(relErr(p.contactRadius(gamma), std::sqrt(a2)), 1e-13);
        EXPECT_EQ(p.coefficient, law.pair(rj, ri).coefficient);  // symmetric in i, j
    }
}

TEST(HertzElastic, GeneralPairForm) {
    const double E = 70e9, nu = 0.25, ri = 1e-3, rj = 3e-4, gamma = 1e-6;
    const double eStar = 1.0 / (2.0 * (1.0 - nu * nu) / E);
    const double rbar = ri * rj / (ri + rj);
    const PowerLaw p = HertzElastic({E, nu}).pair(ri, rj);
    EXPECT_LT(relErr(p.force(gamma), 4.0 / 3.0 * eStar * std::sqrt(rbar) * std::pow(gamma, 1.5)), 1e-13);
    EXPECT_LT(relErr(p.contactRadius(gamma), std::sqrt(rbar * gamma)), 1e-13);
}

TEST(ContactLaws, BadParametersThrowInputError) {
    const double nan = std::nan(""), inf = INFINITY;
    for (double E : {0.0, -1e9, nan, inf}) EXPECT_THROW(HertzElastic({E, 0.3}), InputError) << E;
    for (double nu : {0.5, 0.7, -1.0, -2.0, nan}) EXPECT_THROW(HertzElastic({10e9, nu}), InputError) << nu;
    EXPECT_NO_THROW(HertzElastic({10e9, 0.0}));
    EXPECT_NO_THROW(HertzElastic({10e9, 0.499}));
    for (double kappa : {0.0, -245e9, nan, inf}) EXPECT_THROW(StorakersPlastic({kappa, 5.0}), InputError) << kappa;
    for (double m : {0.999, 0.5, 0.0, -3.0, nan, inf}) EXPECT_THROW(StorakersPlastic({245e9, m}), InputError) << m;
    EXPECT_NO_THROW(StorakersPlastic({245e9, 1.0}));
    // The error names the parameter.
    try {
        StorakersPlastic({245e9, 0.5});
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("m "), std::string::npos) << e.what();
    }
}

TEST(ContactLaws, SceneWithoutLawRaisesInputError) {
    Scene scene;
    EXPECT_THROW(contactModelOf(scene), InputError);
    scene.spheres.push_back({Eigen::Vector3d::Zero(), 1.0});
    EXPECT_THROW(evaluateContacts(scene), InputError);
}

// ---- the registry (pkg/contact/ContactLaws.hpp) ----------------------------------------------------

TEST_P(ContactLawTable, RegistryRebuildsTheLawFromItsValuesAndScalesItToUnitStiffness) {
    const ContactLaw& law = GetParam().law;
    const double R = GetParam().radius;
    std::map<std::string, double> values;
    for (const auto& [keyword, value] : lawValues(law)) values[keyword] = value;
    const ContactLaw rebuilt = makeLaw(lawName(law), values);
    EXPECT_EQ(pairOf(rebuilt, R, 0.7 * R).coefficient, pairOf(law, R, 0.7 * R).coefficient);
    EXPECT_EQ(lawValues(rebuilt), lawValues(law));
    // One attribute per declared parameter, under the registry's names.
    const auto attributes = lawAttributes(law);
    const LawDescription* description = nullptr;
    for (const auto& d : contactLaws())
        if (d.name == lawName(law)) description = &d;
    ASSERT_NE(description, nullptr);
    ASSERT_EQ(attributes.size(), description->parameters.size());
    for (std::size_t k = 0; k < attributes.size(); ++k)
        EXPECT_EQ(attributes[k].first, description->parameters[k].attribute);
    // The unit-stiffness copy: stiffness exactly 1, forces divided by the stiffness.
    const double stiffness = stiffnessOf(law);
    const ContactLaw unit = scaledLaw(law, stiffness);
    EXPECT_EQ(stiffnessOf(unit), 1.0);
    EXPECT_LT(relErr(pairOf(unit, R, R).force(1e-3 * R) * stiffness, pairOf(law, R, R).force(1e-3 * R)), 1e-14);
    EXPECT_EQ(hardeningExponentOf(law), std::holds_alternative<HertzElastic>(law) ? 1.0 : GetParam().p2);
}

TEST(ContactLaws, RegistryNamesUnknownLawsKeywordsAndUnloading) {
    auto message = [](auto&& call) {
        try {
            call();
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    const std::string unknown = message([] { makeLaw("rubber", {}); });
    EXPECT_NE(unknown.find("'rubber'"), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("'hertz'"), std::string::npos) << unknown;
    const std::string keyword = message([] { makeLaw("hertz", {{"kappa", 1.0}}); });
    EXPECT_NE(keyword.find("'kappa'"), std::string::npos) << keyword;
    const std::string unloading = message([] { makeLaw("hertz", {}, ElasticUnloading({200e9, 0.3})); });
    EXPECT_NE(unloading.find("unloading"), std::string::npos) << unloading;
    // Defaults fill what is left out; an unloading law keeps its branch through the scaled copy, in units of kappa.
    const auto storakers = std::get<StorakersPlastic>(makeLaw("storakers", {{"m", 2.0}}, ElasticUnloading({2e11, 0.3})));
    EXPECT_EQ(storakers.params().kappa, StorakersPlastic::Params{}.kappa);
    const auto unit = std::get<StorakersPlastic>(scaledLaw(storakers, storakers.params().kappa));
    EXPECT_EQ(unit.params().kappa, 1.0);
    ASSERT_TRUE(unit.unloading());
    EXPECT_EQ(unit.unloading()->params().youngModulus, 2e11 / storakers.params().kappa);
    EXPECT_EQ(lawAttributes(storakers).size(), 4u);
}
