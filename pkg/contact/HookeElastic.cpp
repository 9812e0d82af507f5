#include "pkg/contact/HookeElastic.hpp"

namespace compacta {

const std::vector<LawField<HookeElastic::Params>>& HookeElastic::fields() {
    static const std::vector<LawField<Params>> f{
        {&Params::k, {"k", "spring_constant", "spring constant", "N/m", Range::above(0.0), true}},
    };
    return f;
}

HookeElastic::HookeElastic(Params p) : params_(p) { checkFields(typeName, fields(), p); }

PowerLaw HookeElastic::pair(double ri, double rj) const {
    const double rbar = ri * rj / (ri + rj);
    return PowerLaw{params_.k, 1.0, rbar};
}

}  // namespace compacta
