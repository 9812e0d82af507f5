#pragma once
#include "core/Errors.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace compacta {

// The one declaration of an engine's parameters.
//
// Each engine's Params struct holds its fields with their defaults (the member initializers: the only default
// of each setting) and declares them once, in a static member template:
//
//     template <class Visitor> static void declare(Visitor& v) {
//         v(&Params::tol, "tol", Range::open(0.0, 1.0), "|r|_inf / f_mean at convergence");
//         v(&Params::fire2, "fire2", "FIRE 2.0 refinements; false: Bitzek et al. 2006");
//     }
//
// with its Python name, where its value may lie (a Range for a number, Choices for a text, nothing for a flag)
// and a one-line doc. Everything else is derived from that declaration by a visitor: the range checks
// (checkParameters, below), the pybind11 properties and their docs (py/bindings/ParameterBinding.hpp), and from
// the bound declaration the Python engine classes, the CLI options, the recording's /parameters and what
// `compacta resume` reads back (py/compacta/parameters.py). An optional field is unset (None) for "automatic".

// Where a number may lie: two bounds (infinite: none), each open or closed.
struct Range {
    double low = -std::numeric_limits<double>::infinity();
    double high = std::numeric_limits<double>::infinity();
    bool lowOpen = true;
    bool highOpen = true;

    static Range open(double lo, double hi) { return {lo, hi, true, true}; }
    static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
    static Range closedOpen(double lo, double hi) { return {lo, hi, false, true}; }
    static Range openClosed(double lo, double hi) { return {lo, hi, true, false}; }
    static Range above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, true}; }
    static Range atLeast(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, true}; }
    static Range finite() { return {}; }

    // NaN and infinities lie in no range.
    bool contains(double v) const {
        return std::isfinite(v) && (lowOpen ? v > low : v >= low) && (highOpen ? v < high : v <= high);
    }
    // "in (0, 1)", ">= 1", "> 0", "a finite number"
    std::string text() const {
        std::ostringstream s;
        const bool hasLow = std::isfinite(low), hasHigh = std::isfinite(high);
        if (hasLow && hasHigh)
            s << "lie in " << (lowOpen ? "(" : "[") << low << ", " << high << (highOpen ? ")" : "]");
        else if (hasLow)
            s << "be " << (lowOpen ? "> " : ">= ") << low;
        else if (hasHigh)
            s << "be " << (highOpen ? "< " : "<= ") << high;
        else
            s << "be a finite number";
        return s.str();
    }
};

// The values a text parameter may take; for an enum field, the names of its values 0, 1, ... in order.
struct Choices {
    std::vector<std::string> values;

    bool contains(const std::string& v) const {
        for (const std::string& c : values)
            if (c == v) return true;
        return false;
    }
    // "'grid' or 'triangulation'"
    std::string text() const {
        std::string s;
        for (std::size_t k = 0; k < values.size(); ++k)
            s += (k == 0 ? "" : k + 1 == values.size() ? " or " : ", ") + ("'" + values[k] + "'");
        return s;
    }
};

namespace parameters {
inline std::string show(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

// The checks of one value, each an InputError "<owner>: <name> must ..., got <value>".
template <class T>
void check(const T& value, const std::string& owner, const char* name, const Range& range) {
    const double v = static_cast<double>(value);
    if (!std::isfinite(v)) throw InputError(owner + ": " + name + " must be finite, got " + show(v));
    if (!range.contains(v)) throw InputError(owner + ": " + name + " must " + range.text() + ", got " + show(v));
}
template <class T>
void check(const std::optional<T>& value, const std::string& owner, const char* name, const Range& range) {
    if (value && !range.contains(static_cast<double>(*value)))
        throw InputError(owner + ": " + name + " must " + range.text() + " (or None: automatic), got " +
                         show(static_cast<double>(*value)));
}
inline void check(const std::string& value, const std::string& owner, const char* name, const Choices& choices) {
    if (!choices.contains(value))
        throw InputError(owner + ": " + name + " must be " + choices.text() + ", got '" + value + "'");
}
template <class E, class = std::enable_if_t<std::is_enum_v<E>>>
void check(E value, const std::string& owner, const char* name, const Choices& choices) {
    const auto index = static_cast<std::size_t>(value);
    if (index >= choices.values.size())
        throw InputError(owner + ": " + name + " must be " + choices.text() + ", got value " + std::to_string(index));
}

// The visitor behind checkParameters.
template <class P>
struct Checker {
    const P& params;
    const std::string& owner;
    template <class T, class Constraint>
    void operator()(T P::*member, const char* name, const Constraint& constraint, const char*) const {
        check(params.*member, owner, name, constraint);
    }
    void operator()(bool P::*, const char*, const char*) const {}  // a flag takes either value
};
}  // namespace parameters

// Checks every declared field of p against its declaration: an InputError naming the first one out of range,
// "<owner>: <name> must lie in (0, 1), got 2". An engine's constructor calls it before any check that relates
// two fields.
template <class P>
void checkParameters(const P& p, const std::string& owner) {
    parameters::Checker<P> checker{p, owner};
    P::declare(checker);
}

}  // namespace compacta
