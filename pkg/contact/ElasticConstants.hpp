#pragma once
#include "core/Errors.hpp"

#include <cmath>
#include <string>

namespace compacta {

// The elastic constants a law's particles are made of (HertzElastic, ElasticUnloading): the check of E and
// nu, and the contact modulus of two spheres of that material.

// An InputError naming `law` unless E is positive and finite and nu lies in (-1, 0.5).
inline void checkElasticConstants(const char* law, double youngModulus, double poissonRatio) {
    if (!(youngModulus > 0.0) || !std::isfinite(youngModulus))
        throw InputError(std::string(law) + ": Young's modulus E must be a positive finite number [Pa]");
    if (!(poissonRatio > -1.0 && poissonRatio < 0.5))
        throw InputError(std::string(law) + ": Poisson's ratio nu must lie in (-1, 0.5)");
}

// [Pa] E* = 1/((1 - nu^2)/E + (1 - nu^2)/E) = E / (2 (1 - nu^2)), both spheres of the same material.
inline double pairContactModulus(double youngModulus, double poissonRatio) {
    return youngModulus / (2.0 * (1.0 - poissonRatio * poissonRatio));
}

}  // namespace compacta
