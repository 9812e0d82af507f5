#pragma once
#include "core/Errors.hpp"
#include "core/Parameters.hpp"

#include <sstream>
#include <string>
#include <vector>

namespace compacta {

// One number a contact law is made of, declared once by the law (its fields()): the bindings make it a
// constructor keyword with its default and a read-only property, `compacta compact` an option --keyword, the
// recorder a /parameters attribute (from which compacta.resume rebuilds the law), and its range (a Range of
// core/Parameters.hpp, as the engines' parameters have) is checked by the law's constructor and by
// compacta.validation alike.
struct LawParameter {
    std::string keyword;    // Python keyword and property, CLI option --keyword
    std::string attribute;  // the recording's /parameters attribute
    std::string doc;        // what it is, e.g. "Young's modulus" (messages, docstrings, --help)
    std::string unit;       // "Pa", "N/m" or "" for a pure number
    Range range;
    // Forces are proportional to it: the solvers take it out (scaledLaw in ContactLaws.hpp, EnergyModel's unit
    // law), and the first such parameter of a law is its stiffness scale.
    bool stiffness = false;
    double defaultValue = 0.0;  // filled from the law's Params{} by LawField
};

// A LawParameter and the field of the law's Params struct that holds it.
template <class Params>
struct LawField {
    double Params::*value;
    LawParameter parameter;

    LawField(double Params::*field, LawParameter p) : value(field), parameter(std::move(p)) {
        parameter.defaultValue = Params{}.*field;
    }
};

// An InputError naming the law, the parameter and its range unless every field of p lies in its range.
template <class Params>
void checkFields(const char* typeName, const std::vector<LawField<Params>>& fields, const Params& p) {
    for (const auto& f : fields) {
        const double x = p.*f.value;
        if (f.parameter.range.contains(x)) continue;
        std::ostringstream message;
        message << typeName << ": " << f.parameter.doc << ' ' << f.parameter.keyword << " must "
                << f.parameter.range.text();
        if (!f.parameter.unit.empty()) message << " [" << f.parameter.unit << "]";
        message << ", got " << x;
        throw InputError(message.str());
    }
}

}  // namespace compacta
