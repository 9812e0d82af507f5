#pragma once
#include <cstddef>

namespace compacta {

// y[i] = x[i]^p for x[i] > 0, through glibc's vector pow (libmvec, within 1 ulp of std::pow on the energy
// loop's overlaps): 4 lanes where the CPU has AVX2, else 2. A Storakers law with m != 1 spends most of a
// FIRE step in pow, 15 ns a call against 6 ns here (measured on this machine's EPYC).
void vectorPow(std::size_t n, const double* x, double p, double* y);

}  // namespace compacta
