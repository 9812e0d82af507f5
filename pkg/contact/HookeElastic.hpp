#pragma once
#include "pkg/contact/LawParameter.hpp"
#include "pkg/contact/PowerLaw.hpp"

#include <limits>
#include <vector>

namespace compacta {

// Linear (Hooke) contact, the harmonic contact of the jamming literature: F = k gamma with one spring constant
// k [N/m] for every contact whatever its radii, and the contact radius of Hertz's geometry, a^2 = Rbar gamma
// (doc/contact-laws.md). W = k gamma^2 / 2. A contact law as pkg/contact/ContactLaws.hpp describes one.
class HookeElastic {
public:
    struct Params {
        double k = 1e5;  // [N/m] spring constant: Hertz's stiffness (E = 10 GPa, nu = 0.3) of two 220 um
                         // spheres at gamma = 3.4e-3 R
    };
    static constexpr const char* name = "hooke";
    static constexpr const char* typeName = "HookeElastic";
    static constexpr const char* summary =
        "linear (Hooke) contact, the harmonic contact of the jamming literature: `F = k gamma`, `a^2 = Rbar gamma`";
    static const std::vector<LawField<Params>>& fields();

    explicit HookeElastic(Params p);
    PowerLaw pair(double ri, double rj) const;
    const Params& params() const { return params_; }
    // F is proportional to a^2: the m -> infinity limit of F ~ a^(2 + 1/m).
    double hardeningExponent() const { return std::numeric_limits<double>::infinity(); }
private:
    Params params_;
};

}  // namespace compacta
