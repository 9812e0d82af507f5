#include "pkg/relax/VectorPow.hpp"

#include <cmath>

// Built with -ffast-math -fopenmp-simd (CMakeLists.txt): glibc declares its vector pow only under
// __FAST_MATH__, and `omp simd` asks for it. Nothing else lives in this file, so fast-math changes nothing
// else (and it is a compile option only: no crtfastmath at link time, the process's FP mode is untouched).

namespace compacta {

__attribute__((target_clones("avx2", "default")))
void vectorPow(std::size_t n, const double* __restrict x, double p, double* __restrict y) {
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i) y[i] = std::pow(x[i], p);
}

}  // namespace compacta
