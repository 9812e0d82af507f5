#pragma once
#include "core/Interaction.hpp"

#include <Eigen/Core>
#include <vector>

namespace compacta {

// Each particle's candidate pairs in candidate order, so that a thread per block of particles can sum the pair
// terms of the gradient with the additions, and in the order, of the serial scatter over the touching pairs
// (x_i += v, x_j -= v, pair after pair): the same bits whatever the number of threads.
class ParticlePairIndex {
public:
    void build(const std::vector<CandidatePair>& candidates, int particles);
    // gradient[3p..3p+2] = sum over p's touching pairs of +v (p is i) or -v (p is j), in candidate order, where
    // touchIndex[k] is candidate k's touching-pair index t (-1: apart) and terms[3t..3t+2] its v. In parallel.
    void accumulate(const std::vector<int>& touchIndex, const std::vector<double>& terms,
                    Eigen::VectorXd& gradient) const;

private:
    std::vector<int> start_;    // per particle, its first entry; one past the last at the end
    std::vector<int> entries_;  // 2 k for the pairs where the particle is i, 2 k + 1 where it is j
};

}  // namespace compacta
