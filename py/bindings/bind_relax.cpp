#include "bindings.hpp"

#include "pkg/relax/FireRelaxation.hpp"
#include "pkg/relax/LbfgsRelaxation.hpp"
#include "pkg/relax/QuasiStaticRelaxation.hpp"

#include <pybind11/stl.h>

namespace py = pybind11;
using namespace compacta;

namespace {
void bind_fire(py::module_& m);
void bind_lbfgs(py::module_& m);
}

void bind_relax(py::module_& m) {
    using Q = QuasiStaticRelaxation;
    py::class_<Q, Engine, std::shared_ptr<Q>>(m, "QuasiStaticRelaxation")
        .def(py::init([](double tol, int maxIterations, double forceThreshold, double maxStep, std::string linear,
                         bool gaussNewton, double minShift, bool lineSearch, int fireAfter, std::string label) {
                 Q::Params p;
                 p.tol = tol;
                 p.maxIterations = maxIterations;
                 p.forceThreshold = forceThreshold;
                 p.maxStep = maxStep;
                 p.linearSolver = std::move(linear);
                 p.gaussNewton = gaussNewton;
                 p.minShift = minShift;
                 p.lineSearch = lineSearch;
                 p.fireAfter = fireAfter;
                 return std::make_shared<Q>(p, std::move(label));
             }),
             py::arg("tol") = 1e-9, py::arg("max_iterations") = 1000, py::arg("force_threshold") = 1e-9,
             py::arg("max_step") = 0.05, py::arg("linear_solver") = "cholmod", py::arg("gauss_newton") = false,
             py::arg("min_shift") = 1e-10, py::arg("line_search") = true, py::arg("fire_after") = 20,
             py::arg("label") = "")
        .def_property_readonly("tol", [](const Q& q) { return q.params().tol; })
        .def_property_readonly("linear_solver", [](const Q& q) { return q.params().linearSolver; });

    bind_fire(m);
    bind_lbfgs(m);
}

namespace {
// FireRelaxation: the FIRE minimizer behind the same interface.
void bind_fire(py::module_& m) {
    using F = FireRelaxation;
    py::class_<F, Engine, std::shared_ptr<F>>(m, "FireRelaxation")
        .def(py::init([](double tol, std::optional<int> maxIterations, double forceThreshold, double maxStep, int nMin,
                         double fInc, double fDec, double alphaStart, double fAlpha, double dtScale, double dtMaxFactor,
                         double dtMinFactor, int initialDelay, int stiffnessEvery, bool fire2,
                         std::optional<int> stallWindow, std::string label) {
                 return std::make_shared<F>(F::Params{tol, maxIterations, forceThreshold, maxStep, nMin, fInc, fDec,
                                                      alphaStart, fAlpha, dtScale, dtMaxFactor, dtMinFactor,
                                                      initialDelay, stiffnessEvery, fire2, stallWindow},
                                            std::move(label));
             }),
             py::arg("tol") = 1e-9, py::arg("max_iterations") = py::none(), py::arg("force_threshold") = 1e-9,
             py::arg("max_step") = 0.05, py::arg("n_min") = 5, py::arg("f_inc") = 1.1, py::arg("f_dec") = 0.5,
             py::arg("alpha_start") = 0.1, py::arg("f_alpha") = 0.99, py::arg("dt_scale") = 0.1,
             py::arg("dt_max_factor") = 13.5, py::arg("dt_min_factor") = 0.02, py::arg("initial_delay") = 20,
             py::arg("stiffness_every") = 100, py::arg("fire2") = true, py::arg("stall_window") = py::none(),
             py::arg("label") = "")
        .def_property_readonly("tol", [](const F& f) { return f.params().tol; })
        // None: FireRelaxation::automaticBudget of the bed it relaxes.
        .def_property_readonly("max_iterations", [](const F& f) { return f.params().maxIterations; })
        .def_static("automatic_budget", &F::automaticBudget, py::arg("particles"))
        .def_property_readonly("stall_window", [](const F& f) { return f.params().stallWindow; })
        .def_static("automatic_stall_window", &F::automaticStallWindow, py::arg("particles"))
        .def_property_readonly("fire2", [](const F& f) { return f.params().fire2; });
}

// LbfgsRelaxation: limited-memory BFGS behind the same interface (the default of compacta compact).
void bind_lbfgs(py::module_& m) {
    using L = LbfgsRelaxation;
    py::class_<L, Engine, std::shared_ptr<L>>(m, "LbfgsRelaxation")
        .def(py::init([](double tol, std::optional<int> maxIterations, double forceThreshold, double maxStep, int memory,
                         double armijo, std::optional<int> stallWindow,
                         std::string label) {
                 return std::make_shared<L>(L::Params{tol, maxIterations, forceThreshold, maxStep, memory, armijo,
                                                      stallWindow},
                                            std::move(label));
             }),
             py::arg("tol") = 1e-9, py::arg("max_iterations") = py::none(), py::arg("force_threshold") = 1e-9,
             py::arg("max_step") = 0.05, py::arg("memory") = 8, py::arg("armijo") = 1e-4,
             py::arg("stall_window") = py::none(),
             py::arg("label") = "")
        .def_property_readonly("tol", [](const L& l) { return l.params().tol; })
        .def_property_readonly("max_iterations", [](const L& l) { return l.params().maxIterations; })
        .def_property_readonly("memory", [](const L& l) { return l.params().memory; })
        .def_static("automatic_budget", &L::automaticBudget, py::arg("particles"));
}
}  // namespace
