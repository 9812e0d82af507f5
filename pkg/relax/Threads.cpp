#include "pkg/relax/Threads.hpp"

#include "core/Errors.hpp"

#include <omp.h>

#include <string>

namespace compacta {

namespace {
// OpenMP's own default is every core (or OMP_NUM_THREADS): set one thread before any parallel region runs.
int startSerial() {
    omp_set_num_threads(1);
    return 1;
}
int configured = startSerial();
}  // namespace

int threads() { return configured; }

void setThreads(int n) {
    if (n < 1) throw InputError("threads must be >= 1, got " + std::to_string(n));
    configured = n;
    omp_set_num_threads(n);
}

}  // namespace compacta
