#pragma once
#include <cstddef>

namespace compacta {

// y[i] = x[i]^p for x[i] > 0, through glibc's vector pow (libmvec): 4 lanes where the CPU has AVX2, else 2.
// A Storakers law with m != 1 spent most of a FIRE step in std::pow. On this machine's EPYC, over overlaps
// of 1e-8 to 5e-8 m at p = 1.05, it took 6 ns a value against 15 ns for std::pow, and the two agreed to
// 1 ulp (2.2e-16 relative).
void vectorPow(std::size_t n, const double* x, double p, double* y);

}  // namespace compacta
