#pragma once
#include "pkg/contact/LawParameter.hpp"

#include <vector>

namespace compacta {

// The elastic constants of a plastic law's unloading branch (StorakersPlastic(..., unloading=...)): the
// particles' Young's modulus and Poisson's ratio. Both spheres of a pair are of this material, so the pair's
// contact modulus is E* = 1/((1 - nu^2)/E + (1 - nu^2)/E) = E / (2 (1 - nu^2)). Declared as a law's parameters
// are (fields(); recorded as /parameters@unloading_youngs_modulus and @unloading_poisson_ratio).
class ElasticUnloading {
public:
    struct Params {
        double youngModulus = 200e9;  // [Pa] E
        double poissonRatio = 0.3;    // nu
    };
    static constexpr const char* typeName = "ElasticUnloading";
    static constexpr const char* summary =
        "elastic unloading of a plastic law: the particles' Young's modulus E [Pa] and Poisson's ratio nu";
    static const std::vector<LawField<Params>>& fields();

    explicit ElasticUnloading(Params p);
    const Params& params() const { return params_; }
    // [Pa] E* of a sphere pair.
    double pairModulus() const;
private:
    Params params_;
};

}  // namespace compacta
