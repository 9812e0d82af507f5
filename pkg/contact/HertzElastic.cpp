#include "pkg/contact/HertzElastic.hpp"

#include "core/Errors.hpp"

#include <cmath>

namespace compacta {

HertzElastic::HertzElastic(Params p) : params_(p) {
    if (!(p.youngModulus > 0.0) || !std::isfinite(p.youngModulus))
        throw InputError("HertzElastic: Young's modulus E must be a positive finite number [Pa]");
    if (!(p.poissonRatio > -1.0 && p.poissonRatio < 0.5))
        throw InputError("HertzElastic: Poisson's ratio nu must lie in (-1, 0.5)");
}

PowerLaw HertzElastic::pair(double ri, double rj) const {
    const double rbar = ri * rj / (ri + rj);
    const double oneMinusNu2 = 1.0 - params_.poissonRatio * params_.poissonRatio;
    const double eStar = 1.0 / (2.0 * oneMinusNu2 / params_.youngModulus);  // both spheres of this material
    return PowerLaw{4.0 / 3.0 * eStar * std::sqrt(rbar), 1.5, rbar};
}

}  // namespace compacta
