#include "pkg/relax/ParticlePairIndex.hpp"

namespace compacta {

void ParticlePairIndex::build(const std::vector<CandidatePair>& candidates, int particles) {
    start_.assign(particles + 1, 0);
    for (const auto& c : candidates) {
        ++start_[c.i + 1];
        ++start_[c.j + 1];
    }
    for (int p = 0; p < particles; ++p) start_[p + 1] += start_[p];
    entries_.resize(2 * candidates.size());
    std::vector<int> next(start_.begin(), start_.end() - 1);
    for (std::size_t k = 0; k < candidates.size(); ++k) {  // k ascending: each particle's entries in order
        entries_[next[candidates[k].i]++] = static_cast<int>(2 * k);
        entries_[next[candidates[k].j]++] = static_cast<int>(2 * k + 1);
    }
}

void ParticlePairIndex::accumulate(const std::vector<int>& touchIndex, const std::vector<double>& terms,
                                   Eigen::VectorXd& gradient) const {
    const int particles = static_cast<int>(start_.size()) - 1;
#pragma omp parallel for schedule(static, 256)
    for (int p = 0; p < particles; ++p) {
        Eigen::Vector3d g = Eigen::Vector3d::Zero();
        for (int e = start_[p]; e < start_[p + 1]; ++e) {
            const int t = touchIndex[entries_[e] >> 1];
            if (t < 0) continue;
            const Eigen::Map<const Eigen::Vector3d> v(&terms[3 * static_cast<std::size_t>(t)]);
            if (entries_[e] & 1)
                g -= v;
            else
                g += v;
        }
        gradient.segment<3>(3 * p) = g;
    }
}

}  // namespace compacta
