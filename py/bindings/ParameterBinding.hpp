#pragma once
#include "bindings.hpp"

#include "core/Parameters.hpp"

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

// Binds an engine and its Params from the one declaration of its fields (core/Parameters.hpp): each field
// becomes a property of <Engine>.Params (set by name, type-checked and range-checked as it is set, its doc the
// declaration's), a read-only property of the engine, and an entry of <Engine>.Params.declaration(), from which
// py/compacta/parameters.py derives the Python engine classes, the CLI options, the recording's /parameters and
// what `compacta resume` reads back.
namespace parameter_binding {

namespace py = pybind11;

template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};

// The field's own type to Python: a number, a flag, a text, None for an unset optional, an enum's name.
template <class T>
py::object toPython(const T& value, const compacta::Choices* choices) {
    if constexpr (IsOptional<T>::value) {
        return value ? toPython(*value, choices) : py::none();
    } else if constexpr (std::is_enum_v<T>) {
        return py::str(choices->values.at(static_cast<std::size_t>(value)));
    } else {
        return py::cast(value);
    }
}

[[noreturn]] inline void wrongType(py::handle value, const std::string& where, const std::string& expected) {
    throw py::type_error(where + " cannot be " + py::repr(value).cast<std::string>() + " (" +
                         py::str(py::type::of(value).attr("__name__")).cast<std::string>() + "): it takes " +
                         expected);
}

// numpy's bool scalar is no Python bool, but is a flag.
inline bool isFlag(py::handle value) {
    return PyBool_Check(value.ptr()) || py::str(py::type::of(value).attr("__name__")).cast<std::string>() == "bool_";
}

// A Python value to the field's type, strictly: a flag is no number, a float is no integer, a number is no
// text. TypeError naming the field otherwise; the range is checked after.
template <class T>
T fromPython(py::handle value, const std::string& where, const compacta::Choices* choices) {
    if constexpr (IsOptional<T>::value) {
        if (value.is_none()) return std::nullopt;
        return fromPython<typename T::value_type>(value, where, choices);
    } else if constexpr (std::is_same_v<T, bool>) {
        if (!isFlag(value)) wrongType(value, where, "True or False");
        return PyObject_IsTrue(value.ptr()) == 1;
    } else if constexpr (std::is_integral_v<T>) {
        if (isFlag(value) || !PyIndex_Check(value.ptr())) wrongType(value, where, "an integer");
        const long long v = py::int_(py::reinterpret_borrow<py::object>(value)).cast<long long>();
        if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max())
            throw compacta::InputError(where + " " + std::to_string(v) + " is out of the integer range");
        return static_cast<T>(v);
    } else if constexpr (std::is_floating_point_v<T>) {
        if (isFlag(value) || PyUnicode_Check(value.ptr()) || !PyNumber_Check(value.ptr()))
            wrongType(value, where, "a number");
        return py::float_(py::reinterpret_borrow<py::object>(value)).cast<double>();
    } else if constexpr (std::is_enum_v<T>) {
        if (!PyUnicode_Check(value.ptr())) wrongType(value, where, "a name, " + choices->text());
        const std::string name = value.cast<std::string>();
        for (std::size_t k = 0; k < choices->values.size(); ++k)
            if (choices->values[k] == name) return static_cast<T>(k);
        throw compacta::InputError(where + " must be " + choices->text() + ", got '" + name + "'");
    } else {
        static_assert(std::is_same_v<T, std::string>, "a declared field is a number, a flag, a text or an enum");
        if (!PyUnicode_Check(value.ptr())) wrongType(value, where, "a text");
        return value.cast<std::string>();
    }
}

template <class T>
const char* typeName() {
    if constexpr (IsOptional<T>::value) return typeName<typename T::value_type>();
    else if constexpr (std::is_same_v<T, bool>) return "bool";
    else if constexpr (std::is_integral_v<T>) return "int";
    else if constexpr (std::is_floating_point_v<T>) return "float";
    else return "str";
}

// The visitor that binds each declared field; declaration lists what it bound.
template <class E, class PyEngine>
struct Binder {
    using P = typename E::Params;
    py::class_<P>& params;
    PyEngine& engine;
    std::string owner;
    py::list declaration;

    // A number (Range) or a text or enum (Choices).
    template <class T, class Constraint>
    void operator()(T P::*member, const char* name, const Constraint& constraint, const char* doc) {
        const compacta::Choices* choices = nullptr;
        if constexpr (std::is_same_v<Constraint, compacta::Choices>) choices = &constraint;
        const std::string owner_ = owner;
        bind(member, name, doc, choices ? std::optional<compacta::Choices>(*choices) : std::nullopt,
             [constraint, owner_, name](const T& v) { compacta::parameters::check(v, owner_, name, constraint); });
        py::dict entry = describe(member, name, doc, choices);
        if constexpr (std::is_same_v<Constraint, compacta::Choices>) {
            entry["choices"] = py::cast(constraint.values);
        } else {
            entry["low"] = constraint.low;
            entry["high"] = constraint.high;
            entry["low_open"] = constraint.lowOpen;
            entry["high_open"] = constraint.highOpen;
        }
        declaration.append(entry);
    }
    // A flag.
    void operator()(bool P::*member, const char* name, const char* doc) {
        bind(member, name, doc, std::nullopt, [](bool) {});
        declaration.append(describe(member, name, doc, nullptr));
    }

private:
    template <class T, class Check>
    void bind(T P::*member, const char* name, const char* doc, std::optional<compacta::Choices> choices, Check check) {
        const std::string where = owner + ": " + name;
        params.def_property(
            name, [member, choices](const P& p) { return toPython(p.*member, choices ? &*choices : nullptr); },
            [member, where, choices, check](P& p, py::handle value) {
                T v = fromPython<T>(value, where, choices ? &*choices : nullptr);
                check(v);
                p.*member = std::move(v);
            },
            doc);
        engine.def_property_readonly(
            name, [member, choices](const E& e) { return toPython(e.params().*member, choices ? &*choices : nullptr); },
            doc);
    }

    template <class T>
    static py::dict describe(T P::*member, const char* name, const char* doc, const compacta::Choices* choices) {
        py::dict entry;
        entry["name"] = name;
        entry["type"] = typeName<T>();
        entry["optional"] = IsOptional<T>::value;
        entry["default"] = toPython(P{}.*member, choices);  // the member initializer: the one default
        entry["doc"] = doc;
        return entry;
    }
};

}  // namespace parameter_binding

// An engine class E built from its Params and a label, with E::Params bound from its declaration: every field
// a property of the Params and a read-only property of the engine, and E.Params.declaration() the list of
// {name, type, optional, default, doc, low/high/low_open/high_open or choices}.
template <class E, class PyEngine>
void defDeclaredParams(PyEngine& engine, const char* paramsDoc) {
    namespace py = pybind11;
    using P = typename E::Params;
    py::class_<P> params(engine, "Params", paramsDoc);
    params.def(py::init<>());
    parameter_binding::Binder<E, PyEngine> binder{params, engine, py::str(engine.attr("__name__")), py::list()};
    P::declare(binder);
    params.attr("_declaration") = py::tuple(binder.declaration);
    params.def_static(
        "declaration", []() { return py::list(py::type::of<P>().attr("_declaration")); },
        "every field of this Params, in declaration order: name, type, optional, default, doc, and its range "
        "(low, high, low_open, high_open) or its choices");
    defFromParams<E>(engine);
}
