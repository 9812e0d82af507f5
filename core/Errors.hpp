#pragma once
#include <stdexcept>
#include <string>

namespace compacta {

// Base of every error compacta raises; the bindings map each to a Python exception of the same name.
class CompactaError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A parameter or a scene that cannot be simulated (bad value, missing engine, missing law).
class InputError : public CompactaError {
public:
    using CompactaError::CompactaError;
};

// The static solver could not reach its tolerance: the state is not an equilibrium and is never recorded.
class ConvergenceError : public CompactaError {
public:
    ConvergenceError(long step, double residual, const std::string& why);
    long step() const { return step_; }
    double residual() const { return residual_; }
    const std::string& why() const { return why_; }
private:
    long step_;
    double residual_;
    std::string why_;
};

}  // namespace compacta
