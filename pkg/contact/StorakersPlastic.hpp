#pragma once
#include "pkg/contact/ElasticUnloading.hpp"
#include "pkg/contact/LawParameter.hpp"
#include "pkg/contact/PowerLaw.hpp"

#include <optional>
#include <vector>

namespace compacta {

// Storakers contact of rigid-plastic spheres with power-law hardening sigma = kappa eps^(1/m) (SPEC 2):
// a^2 = 2 c^2 Rbar gamma, F = pi k kappa a^2 (a / (2 Rbar))^(1/m), k = 3 6^(-1/m), c^2 = 1.43 e^(-0.97/m).
// With an ElasticUnloading the law has memory: a contact below the largest overlap it reached follows the
// elastic branch of UnloadingLaw.hpp; without one it is path-independent (the power law alone).
// A contact law as pkg/contact/ContactLaws.hpp describes one.
class StorakersPlastic {
public:
    struct Params {
        double kappa = 245e9;  // [Pa] plastic stiffness
        double m = 5.0;        // hardening exponent, >= 1 (m = 1: linear hardening)
    };
    static constexpr const char* name = "storakers";
    static constexpr const char* typeName = "StorakersPlastic";
    static constexpr const char* summary =
        "Storakers contact of rigid-plastic spheres with power-law hardening `sigma = kappa eps^(1/m)`: "
        "`a^2 = 2 c^2 Rbar gamma`, `F = pi k kappa a^2 (a / (2 Rbar))^(1/m)`, `k = 3 6^(-1/m)`, "
        "`c^2 = 1.43 exp(-0.97/m)`; with unloading=ElasticUnloading(E=, nu=) it unloads elastically";
    static const std::vector<LawField<Params>>& fields();

    explicit StorakersPlastic(Params p, std::optional<ElasticUnloading> unloading = std::nullopt);
    // The plastic (loading) law of a pair of radii ri, rj.
    PowerLaw pair(double ri, double rj) const;
    const Params& params() const { return params_; }
    const std::optional<ElasticUnloading>& unloading() const { return unloading_; }
    double hardeningExponent() const { return params_.m; }
    double k() const;   // 3 6^(-1/m)
    double c2() const;  // 1.43 exp(-0.97/m)
private:
    Params params_;
    std::optional<ElasticUnloading> unloading_;
};

}  // namespace compacta
