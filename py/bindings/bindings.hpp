#pragma once
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <utility>

// One function per package folder, each defined in its bind_<folder>.cpp and called from module.cpp.
void bind_core(pybind11::module_& m);
void bind_contact(pybind11::module_& m);
void bind_topology(pybind11::module_& m);
void bind_relax(pybind11::module_& m);
void bind_loading(pybind11::module_& m);
void bind_packing(pybind11::module_& m);
void bind_record(pybind11::module_& m);

// An engine class built from its bound Params (E::Params, one def_readwrite per field) and a label, with a
// read-only copy of its Params: py/compacta/engines.py sets a script's keywords on the Params by name.
template <class E, class PyClass>
void defFromParams(PyClass& cls) {
    cls.def(pybind11::init([](const typename E::Params& p, std::string label) {
                return std::make_shared<E>(p, std::move(label));
            }),
            pybind11::arg("params"), pybind11::arg("label") = "")
        .def_property_readonly("params", [](const E& e) { return e.params(); });
}
