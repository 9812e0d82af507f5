#include "pkg/relax/LbfgsKernels.hpp"

namespace compacta::lbfgs {

double axpyThenDot(double a, const float* u, const float* w, double* x, std::size_t n) {
    if (!w) {
        for (std::size_t j = 0; j < n; ++j) x[j] -= a * double(u[j]);
        return 0.0;
    }
    double sum = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
        x[j] -= a * double(u[j]);
        sum += double(w[j]) * x[j];
    }
    return sum;
}

double dot(const float* u, const double* x, std::size_t n) {
    double sum = 0.0;
    for (std::size_t j = 0; j < n; ++j) sum += double(u[j]) * x[j];
    return sum;
}

double dot(const float* u, const float* v, std::size_t n) {
    double sum = 0.0;
    for (std::size_t j = 0; j < n; ++j) sum += double(u[j]) * double(v[j]);
    return sum;
}

}  // namespace compacta::lbfgs
