#pragma once
#include "pkg/contact/LawParameter.hpp"

#include <string>
#include <vector>

namespace compacta {

// The elastic constants a law's particles are made of (HertzElastic, ElasticUnloading): their declaration,
// and the contact modulus of two spheres of that material.

// E [Pa] and nu as the fields of a Params struct with youngModulus and poissonRatio; the recording's attributes
// are attributePrefix + "youngs_modulus" and + "poisson_ratio".
template <class Params>
std::vector<LawField<Params>> elasticFields(const std::string& attributePrefix) {
    return {{&Params::youngModulus,
             {"E", attributePrefix + "youngs_modulus", "Young's modulus", "Pa", Range::above(0.0), true}},
            {&Params::poissonRatio,
             {"nu", attributePrefix + "poisson_ratio", "Poisson's ratio", "", Range::open(-1.0, 0.5)}}};
}

// [Pa] E* = 1/((1 - nu^2)/E + (1 - nu^2)/E) = E / (2 (1 - nu^2)), both spheres of the same material.
inline double pairContactModulus(double youngModulus, double poissonRatio) {
    return youngModulus / (2.0 * (1.0 - poissonRatio * poissonRatio));
}

}  // namespace compacta
