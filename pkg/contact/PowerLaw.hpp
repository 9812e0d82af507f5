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

    double force(double gamma) const { return gamma > 0.0 ? coefficient * power(gamma) : 0.0; }
    double stiffness(double gamma) const {
        return gamma > 0.0 ? coefficient * exponent * std::pow(gamma, exponent - 1.0) : 0.0;
    }
    double energy(double gamma) const {
        return gamma > 0.0 ? coefficient * std::pow(gamma, exponent + 1.0) / (exponent + 1.0) : 0.0;
    }
    double contactRadius(double gamma) const { return gamma > 0.0 ? std::sqrt(areaFactor * gamma) : 0.0; }

    // gamma^p; p = 3/2 (Hertz, Storakers m = 1) as gamma sqrt(gamma), 4 ns against 16 ns for std::pow.
    double power(double gamma) const { return exponent == 1.5 ? gamma * std::sqrt(gamma) : std::pow(gamma, exponent); }

    // Force and stored energy with one pow: the energy evaluation's hot path.
    void forceAndEnergy(double gamma, double& f, double& w) const {
        if (gamma <= 0.0) {
            f = w = 0.0;
            return;
        }
        f = coefficient * power(gamma);
        w = f * gamma / (exponent + 1.0);
    }

    // Force and stiffness with one pow: the solver's hot path.
    void forceAndStiffness(double gamma, double& f, double& k) const {
        if (gamma <= 0.0) {
            f = k = 0.0;
            return;
        }
        const double g = coefficient * std::pow(gamma, exponent - 1.0);
        f = g * gamma;
        k = exponent * g;
    }
};

}  // namespace compacta
