#include "pkg/contact/ElasticUnloading.hpp"

#include "pkg/contact/ElasticConstants.hpp"

namespace compacta {

ElasticUnloading::ElasticUnloading(Params p) : params_(p) {
    checkElasticConstants("ElasticUnloading", p.youngModulus, p.poissonRatio);
}

double ElasticUnloading::pairModulus() const {
    return pairContactModulus(params_.youngModulus, params_.poissonRatio);
}

}  // namespace compacta
