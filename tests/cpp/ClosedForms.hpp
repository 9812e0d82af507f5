#pragma once
#include "pkg/contact/PowerLaw.hpp"

#include <cmath>
#include <functional>

// Root finding for the closed-form references of the solver tests (test_relaxation.cpp, test_fire.cpp).
namespace compacta::closed_form {

// gamma with law.force(gamma) = f, by bisection from [0, firstGuess] widened until it brackets.
inline double invert(const PowerLaw& law, double f, double firstGuess) {
    double lo = 0.0, hi = firstGuess;
    while (law.force(hi) < f) hi *= 2.0;
    for (int k = 0; k < 200; ++k) {
        const double mid = 0.5 * (lo + hi);
        (law.force(mid) < f ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

// f with total(f) = target for an increasing total(f), by bisection.
inline double solveForce(const std::function<double(double)>& total, double target) {
    double lo = 0.0, hi = 1e-9;
    while (total(hi) < target) hi *= 2.0;
    for (int k = 0; k < 200; ++k) {
        const double mid = 0.5 * (lo + hi);
        (total(mid) < target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

inline double relErr(double a, double b) { return std::abs(a - b) / std::abs(b); }

}  // namespace compacta::closed_form
