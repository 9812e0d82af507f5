#include "bindings.hpp"

#include "pkg/relax/QuasiStaticRelaxation.hpp"

#include <pybind11/stl.h>

namespace py = pybind11;
using namespace compacta;

void bind_relax(py::module_& m) {
    using Q = QuasiStaticRelaxation;
    py::class_<Q, Engine, std::shared_ptr<Q>>(m, "QuasiStaticRelaxation")
        .def(py::init([](double tol, int maxIterations, double forceThreshold, double maxStep, std::string linear,
                         bool gaussNewton, double minShift, bool lineSearch, std::string label) {
                 return std::make_shared<Q>(
                     Q::Params{tol, maxIterations, forceThreshold, maxStep, std::move(linear), gaussNewton, minShift,
                               lineSearch},
                     std::move(label));
             }),
             py::arg("tol") = 1e-9, py::arg("max_iterations") = 1000, py::arg("force_threshold") = 1e-9,
             py::arg("max_step") = 0.05, py::arg("linear_solver") = "cholmod", py::arg("gauss_newton") = false,
             py::arg("min_shift") = 1e-10, py::arg("line_search") = true, py::arg("label") = "")
        .def_property_readonly("tol", [](const Q& q) { return q.params().tol; })
        .def_property_readonly("linear_solver", [](const Q& q) { return q.params().linearSolver; });
}
