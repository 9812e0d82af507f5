#include "pkg/contact/ElasticUnloading.hpp"

#include "pkg/contact/ElasticConstants.hpp"

namespace compacta {

const std::vector<LawField<ElasticUnloading::Params>>& ElasticUnloading::fields() {
    static const std::vector<LawField<Params>> f = elasticFields<Params>("unloading_");
    return f;
}

ElasticUnloading::ElasticUnloading(Params p) : params_(p) { checkFields(typeName, fields(), p); }

double ElasticUnloading::pairModulus() const {
    return pairContactModulus(params_.youngModulus, params_.poissonRatio);
}

}  // namespace compacta
