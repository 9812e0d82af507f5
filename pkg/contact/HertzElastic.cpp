#include "pkg/contact/HertzElastic.hpp"

#include "pkg/contact/ElasticConstants.hpp"

#include <cmath>

namespace compacta {

const std::vector<LawField<HertzElastic::Params>>& HertzElastic::fields() {
    static const std::vector<LawField<Params>> f = elasticFields<Params>("");
    return f;
}

HertzElastic::HertzElastic(Params p) : params_(p) { checkFields(typeName, fields(), p); }

PowerLaw HertzElastic::pair(double ri, double rj) const {
    const double rbar = ri * rj / (ri + rj);
    const double eStar = pairContactModulus(params_.youngModulus, params_.poissonRatio);
    return PowerLaw{4.0 / 3.0 * eStar * std::sqrt(rbar), 1.5, rbar};
}

}  // namespace compacta
