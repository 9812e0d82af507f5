#pragma once
#include <pybind11/pybind11.h>

// One function per package folder, each defined in its bind_<folder>.cpp and called from module.cpp.
void bind_core(pybind11::module_& m);
void bind_contact(pybind11::module_& m);
void bind_topology(pybind11::module_& m);
void bind_relax(pybind11::module_& m);
void bind_loading(pybind11::module_& m);
void bind_packing(pybind11::module_& m);
void bind_record(pybind11::module_& m);
