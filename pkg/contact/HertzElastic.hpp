#pragma once
#include "pkg/contact/LawParameter.hpp"
#include "pkg/contact/PowerLaw.hpp"

#include <vector>

namespace compacta {

// Hertz contact of elastic spheres (SPEC 2): F = (4/3) E* Rbar^(1/2) gamma^(3/2), a^2 = Rbar gamma.
// A contact law as pkg/contact/ContactLaws.hpp describes one.
class HertzElastic {
public:
    struct Params {
        double youngModulus = 10e9;  // [Pa] E
        double poissonRatio = 0.3;   // nu
    };
    static constexpr const char* name = "hertz";
    static constexpr const char* typeName = "HertzElastic";
    static constexpr const char* summary =
        "Hertz contact of elastic spheres: `F = (4/3) E* Rbar^(1/2) gamma^(3/2)`, `a^2 = Rbar gamma`, "
        "`E* = E / (2 (1 - nu^2))`";
    static const std::vector<LawField<Params>>& fields();

    explicit HertzElastic(Params p);
    // Law of a pair of spheres of this material with radii ri, rj.
    PowerLaw pair(double ri, double rj) const;
    const Params& params() const { return params_; }
    // F is proportional to a^3: Storakers' shape at m = 1 (the force distributions of SPEC 5).
    double hardeningExponent() const { return 1.0; }
private:
    Params params_;
};

}  // namespace compacta
