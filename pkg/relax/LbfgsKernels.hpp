#pragma once
#include <cstddef>

namespace compacta::lbfgs {

// The vector sweeps of the L-BFGS two-loop recursion over single-precision curvature pairs. They are
// memory-bound (4 m sweeps of 3N values per iteration), so the pairs are stored as float, and the file is
// compiled with reassociation allowed so the compiler vectorizes the double-precision sums (see
// CMakeLists.txt); plain ordered sums run serially.

// x -= a u, then returns w . x of the updated x (0 when w is null): one sweep of x.
double axpyThenDot(double a, const float* u, const float* w, double* x, std::size_t n);
// u . x
double dot(const float* u, const double* x, std::size_t n);
// u . v in double precision
double dot(const float* u, const float* v, std::size_t n);

}  // namespace compacta::lbfgs
