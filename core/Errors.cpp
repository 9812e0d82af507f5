#include "core/Errors.hpp"

#include <sstream>

namespace compacta {

namespace {
std::string describe(long step, double residual, const std::string& why) {
    std::ostringstream out;
    out << "step " << step << ": relaxation did not converge (residual |r|_inf/f_mean = " << residual << "): "
        << why;
    return out.str();
}
}  // namespace

ConvergenceError::ConvergenceError(long step, double residual, const std::string& why)
    : CompactaError(describe(step, residual, why)), step_(step), residual_(residual), why_(why) {}

}  // namespace compacta
