#pragma once
#include <cmath>

namespace compacta {

// Both laws of the study are power laws in the overlap: F = C gamma^p, a^2 = A gamma. This value type
// evaluates one such law for one kind of contact; the engines build it once per contact kind and run
// a tight loop over it, with no virtual call per contact.
struct PowerLaw {
    double coefficient = 0.0;  // C [N m^-p]
    double exponent = 1.5;     // p
    double areaFactor = 0.0;   // A [m]: a^2 = A gamma
    double energyFactor = 1.0 / 2.5;  // 1/(p + 1): W = F gamma/(p + 1) by a product (a division was the
                                      // hottest instruction of the energy loop)

    PowerLaw() = default;
    PowerLaw(double c, double p, double a) : coefficient(c), exponent(p), areaFactor(a), energyFactor(1.0 / (p + 1.0)) {}

    double force(double gamma) const { return gamma > 0.0 ? coefficient * power(gamma) : 0.0; }
    double stiffness(double gamma) const {
        return gamma > 0.0 ? coefficient * exponent * powerMinusOne(gamma) : 0.0;
    }
    double energy(double gamma) const {
        return gamma > 0.0 ? coefficient * power(gamma) * gamma * energyFactor : 0.0;
    }
    double contactRadius(double gamma) const { return gamma > 0.0 ? std::sqrt(areaFactor * gamma) : 0.0; }

    // gamma^p; p = 3/2 (Hertz, Storakers m = 1) as gamma sqrt(gamma), 4 ns against 16 ns for std::pow.
    double power(double gamma) const { return exponent == 1.5 ? gamma * std::sqrt(gamma) : std::pow(gamma, exponent); }
    double powerMinusOne(double gamma) const { return exponent == 1.5 ? std::sqrt(gamma) : std::pow(gamma, exponent - 1.0); }

    // Force and stored energy with one pow: the energy evaluation's hot path.
    void forceAndEnergy(double gamma, double& f, double& w) const {
        if (gamma <= 0.0) {
            f = w = 0.0;
            return;
        }
        f = coefficient * power(gamma);
        w = f * gamma * energyFactor;
    }

    // Force and stiffness with one pow: the solver's hot path.
    void forceAndStiffness(double gamma, double& f, double& k) const {
        if (gamma <= 0.0) {
            f = k = 0.0;
            return;
        }
        const double g = coefficient * powerMinusOne(gamma);
        f = g * gamma;
        k = exponent * g;
    }
};

}  // namespace compacta
