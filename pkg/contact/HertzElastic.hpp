#pragma once
#include "pkg/contact/PowerLaw.hpp"

#include <string>

namespace compacta {

// Hertz contact of elastic spheres (SPEC 2): F = (4/3) E* Rbar^(1/2) gamma^(3/2), a^2 = Rbar gamma.
class HertzElastic {
public:
    struct Params {
        double youngModulus = 10e9;  // [Pa] E
        double poissonRatio = 0.3;   // nu
    };
    explicit HertzElastic(Params p);
    // Law of a pair of spheres of this material with radii ri, rj.
    PowerLaw pair(double ri, double rj) const;
    const Params& params() const { return params_; }
    static constexpr const char* name = "hertz";
private:
    Params params_;
};

}  // namespace compacta
