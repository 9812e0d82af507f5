#pragma once
#include "core/Collider.hpp"
#include "core/Errors.hpp"
#include "core/Scene.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace compacta {

// Small pieces both static solvers use (QuasiStaticRelaxation, FireRelaxation).

// Wall time since construction, for the per-part timings of RelaxationStats.
class Stopwatch {
public:
    Stopwatch() : start_(std::chrono::steady_clock::now()) {}
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }
private:
    std::chrono::steady_clock::time_point start_;
};

// Largest displacement of any particle in a stacked (3N) displacement vector.
inline double largestParticleStep(const Eigen::VectorXd& p) {
    double worst2 = 0.0;
    for (Eigen::Index i = 0; i < p.size() / 3; ++i) worst2 = std::max(worst2, p.segment<3>(3 * i).squaredNorm());
    return std::sqrt(worst2);
}

// The scene's collider, which every static solver refreshes after moving particles.
inline Collider& colliderOf(Scene& scene, const char* solver) {
    Collider* collider = scene.findEngine<Collider>();
    if (!collider)
        throw InputError(std::string(solver) +
                         " needs a collider in scene.engines (e.g. RegularTriangulationCollider)");
    return *collider;
}

}  // namespace compacta
