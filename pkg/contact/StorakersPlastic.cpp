#include "pkg/contact/StorakersPlastic.hpp"

#include <cmath>

namespace compacta {

const std::vector<LawField<StorakersPlastic::Params>>& StorakersPlastic::fields() {
    static const std::vector<LawField<Params>> f{
        {&Params::kappa, {"kappa", "kappa", "plastic stiffness", "Pa", Range::above(0.0), true}},
        {&Params::m, {"m", "m", "hardening exponent", "", Range::atLeast(1.0)}},
    };
    return f;
}

StorakersPlastic::StorakersPlastic(Params p, std::optional<ElasticUnloading> unloading)
    : params_(p), unloading_(unloading) {
    checkFields(typeName, fields(), p);
}

double StorakersPlastic::k() const { return 3.0 * std::pow(6.0, -1.0 / params_.m); }
double StorakersPlastic::c2() const { return 1.43 * std::exp(-0.97 / params_.m); }

PowerLaw StorakersPlastic::pair(double ri, double rj) const {
    const double rbar = ri * rj / (ri + rj);
    const double invM = 1.0 / params_.m;
    const double areaFactor = 2.0 * c2() * rbar;  // a^2 = areaFactor gamma
    // F = pi k kappa (A gamma)^(1 + 1/(2m)) (2 Rbar)^(-1/m)
    const double exponent = 1.0 + 0.5 * invM;
    const double coefficient =
        M_PI * k() * params_.kappa * std::pow(areaFactor, exponent) * std::pow(2.0 * rbar, -invM);
    return PowerLaw{coefficient, exponent, areaFactor};
}

}  // namespace compacta
