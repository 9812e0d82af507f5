#pragma once
// The Python classes of the contact laws, generated from their registration (pkg/contact/ContactLaws.hpp):
// one class per law, whose constructor keywords, defaults, properties, docstring and repr come from the law's
// declared fields(), so a new law needs no binding code. Used by bind_contact.cpp.
#include "ParameterBinding.hpp"
#include "pkg/contact/ContactLaws.hpp"
#include "pkg/contact/ContactModel.hpp"

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <deque>
#include <set>
#include <sstream>
#include <string>

namespace compacta::law_classes {

namespace py = pybind11;

// Keeps the generated docstrings alive for as long as the module (pybind11 keeps the pointers it is given).
inline const char* keep(std::string text) {
    static std::deque<std::string> texts;
    texts.push_back(std::move(text));
    return texts.back().c_str();
}

inline std::string parameterLine(const LawParameter& p) {
    std::ostringstream out;
    out << "- " << p.keyword << ": " << p.doc << (p.unit.empty() ? "" : " [" + p.unit + "]") << ", "
        << "must " << p.range.text() << ", default " << p.defaultValue << " (recorded as /parameters@"
        << p.attribute << ")";
    return out.str();
}

// The class docstring: the summary and a list of the keywords.
template <class T>
std::string classDoc(bool unloading) {
    std::string doc = std::string(T::summary) + ".\n\nKeywords (or positional, in this order):\n\n";
    for (const auto& f : T::fields()) doc += parameterLine(f.parameter) + "\n";
    if (unloading) doc += "- unloading (keyword only): an ElasticUnloading, or None for a path-independent law\n";
    return doc;
}

// A number, strictly as an engine parameter's (a flag or a text is no number): a TypeError naming it otherwise.
inline double number(const char* typeName, const std::string& keyword, const py::handle& value) {
    return parameter_binding::fromPython<double>(value, std::string(typeName) + ": " + keyword, nullptr);
}

// T::Params from a call's arguments, positional in declaration order or by keyword, the defaults for the rest;
// a TypeError, as Python's own, for an extra positional argument, a keyword given twice or an unknown keyword
// (`allowed` are further keywords the caller reads itself).
template <class T>
typename T::Params paramsFrom(const py::args& args, const py::kwargs& kwargs, const std::set<std::string>& allowed) {
    const auto& fields = T::fields();
    const std::string type = T::typeName;
    if (args.size() > fields.size())
        throw py::type_error(type + "() takes at most " + std::to_string(fields.size()) + " positional arguments (" +
                             std::to_string(args.size()) + " given)");
    typename T::Params p;
    std::set<std::string> declared;
    for (std::size_t k = 0; k < fields.size(); ++k) {
        const std::string& keyword = fields[k].parameter.keyword;
        declared.insert(keyword);
        const bool named = kwargs.contains(keyword);
        if (k < args.size() && named)
            throw py::type_error(type + "() got multiple values for argument '" + keyword + "'");
        if (k < args.size()) p.*fields[k].value = number(T::typeName, keyword, args[k]);
        if (named) p.*fields[k].value = number(T::typeName, keyword, kwargs[keyword.c_str()]);
    }
    for (const auto& item : kwargs) {
        const auto keyword = item.first.cast<std::string>();
        if (!declared.count(keyword) && !allowed.count(keyword))
            throw py::type_error(type + "() got an unexpected keyword argument '" + keyword + "'");
    }
    return p;
}

// The unloading=... keyword of a law with elastic unloading: None or an ElasticUnloading.
inline std::optional<ElasticUnloading> unloadingArgument(const char* typeName, const py::kwargs& kwargs) {
    if (!kwargs.contains("unloading") || kwargs["unloading"].is_none()) return std::nullopt;
    const py::handle u = kwargs["unloading"];
    if (!py::isinstance<ElasticUnloading>(u))
        throw py::type_error(std::string(typeName) + ": unloading must be an ElasticUnloading(E=, nu=) or None, got " +
                             py::repr(u).cast<std::string>());
    return u.cast<ElasticUnloading>();
}

// "TypeName(kw=value, ...)" with Python's float repr, so that it reads back as the same object.
template <class T>
std::string reprOf(const T& t) {
    std::string out = std::string(T::typeName) + "(";
    for (const auto& f : T::fields()) {
        if (out.back() != '(') out += ", ";
        out += f.parameter.keyword + "=" + py::repr(py::float_(t.params().*f.value)).template cast<std::string>();
    }
    if constexpr (HasUnloading<T>::value) {
        if (t.unloading()) out += ", unloading=" + reprOf(*t.unloading());
    }
    return out + ")";
}

// The class of a parameter set (a law or an ElasticUnloading): constructor, one read-only property per field,
// repr.
template <class T>
py::class_<T> bindParameters(py::module_& m) {
    constexpr bool unloading = HasUnloading<T>::value;
    py::class_<T> c(m, T::typeName, keep(classDoc<T>(unloading)));
    c.def(py::init([](py::args args, py::kwargs kwargs) {
        const std::set<std::string> extra = unloading ? std::set<std::string>{"unloading"} : std::set<std::string>{};
        const auto p = paramsFrom<T>(args, kwargs, extra);
        if constexpr (unloading) {
            return T(p, unloadingArgument(T::typeName, kwargs));
        } else {
            return T(p);
        }
    }));
    for (const auto& f : T::fields()) {
        const auto field = f.value;
        c.def_property_readonly(
            f.parameter.keyword.c_str(), [field](const T& t) { return t.params().*field; },
            keep(f.parameter.doc + (f.parameter.unit.empty() ? "" : " [" + f.parameter.unit + "]")));
    }
    c.def("__repr__", &reprOf<T>);
    return c;
}

// What a law's class has beyond the generated members (bind_contact.cpp specializes it, e.g. Storakers' k and c2).
template <class Law>
void bindExtras(py::class_<Law>&) {}

// A law's class: its parameters, and the name, pair law, hardening exponent and stiffness scale (and for a law
// with elastic unloading the unloading and the law of one contact for its history) every law has.
template <class Law>
void bindLaw(py::module_& m) {
    constexpr bool unloading = HasUnloading<Law>::value;
    py::class_<Law> c = bindParameters<Law>(m);
    c.attr("name") = Law::name;
    c.def("pair", &Law::pair, py::arg("r_i"), py::arg("r_j"), "the power law of a pair of spheres of radii r_i, r_j");
    c.def_property_readonly("hardening_exponent", &Law::hardeningExponent,
                            "m of F ~ a^(2 + 1/m) (SPEC 5's force distributions); inf for F ~ a^2");
    c.def_property_readonly("stiffness", [](const Law& l) { return stiffnessOf(ContactLaw(l)); },
                            "the stiffness scale: the first stiffness parameter, forces are proportional to it");
    if constexpr (unloading) {
        c.def_property_readonly("unloading", &Law::unloading);
        c.def(
            "pair_with_history",
            [](const Law& l, double ri, double rj, double gammaMax) {
                return ContactModel{l, false}.pairWithHistory(ri, rj, gammaMax);
            },
            py::arg("r_i"), py::arg("r_j"), py::arg("max_overlap"));
    }
    bindExtras(c);
}

inline py::dict describeParameter(const LawParameter& p) {
    return py::dict(py::arg("keyword") = p.keyword, py::arg("attribute") = p.attribute, py::arg("doc") = p.doc,
                    py::arg("unit") = p.unit, py::arg("default") = p.defaultValue, py::arg("low") = p.range.low,
                    py::arg("high") = p.range.high, py::arg("low_included") = !p.range.lowOpen,
                    py::arg("high_included") = !p.range.highOpen, py::arg("stiffness") = p.stiffness);
}

// _compacta.contact_laws(): every registered law as a dict (name, class, summary, parameters, unloading).
inline py::list describeLaws() {
    py::list out;
    for (const auto& law : contactLaws()) {
        py::dict d;
        d["name"] = law.name;
        d["class"] = law.typeName;
        d["summary"] = law.summary;
        py::list parameters;
        for (const auto& p : law.parameters) parameters.append(describeParameter(p));
        d["parameters"] = parameters;
        py::list unloading;
        if (law.unloading)
            for (const auto& p : parametersOf(ElasticUnloading::fields())) unloading.append(describeParameter(p));
        d["unloading"] = law.unloading ? py::object(unloading) : py::object(py::none());
        out.append(d);
    }
    return out;
}

// The registered law a Python object is, or a TypeError naming what it is.
template <std::size_t I = 0>
ContactLaw lawOf(const py::handle& law) {
    if constexpr (I == std::variant_size_v<ContactLaw>) {
        std::string names;
        for (const auto& d : contactLaws()) names += (names.empty() ? "" : ", ") + d.typeName;
        throw py::type_error("law must be a contact law (" + names + "), got " + py::repr(law).cast<std::string>());
    } else {
        using Law = std::variant_alternative_t<I, ContactLaw>;
        if (py::isinstance<Law>(law)) return law.cast<Law>();
        return lawOf<I + 1>(law);
    }
}

template <std::size_t... I>
void bindAll(py::module_& m, std::index_sequence<I...>) {
    (bindLaw<std::variant_alternative_t<I, ContactLaw>>(m), ...);
}

// Binds every registered law.
inline void bindLaws(py::module_& m) { bindAll(m, std::make_index_sequence<std::variant_size_v<ContactLaw>>{}); }

}  // namespace compacta::law_classes
