#include "bindings.hpp"

#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/FireRelaxation.hpp"
#include "pkg/relax/GradientFlowRelaxation.hpp"
#include "pkg/relax/LbfgsRelaxation.hpp"
#include "pkg/relax/NewtonRelaxation.hpp"
#include "pkg/relax/Threads.hpp"

#include <pybind11/stl.h>

namespace py = pybind11;
using namespace compacta;

namespace {
void bind_fire(py::module_& m);
void bind_lbfgs(py::module_& m);
void bind_gradient_flow(py::module_& m);
}

// Each solver's Params struct is bound once, field by field and by name, as <Solver>.Params (its defaults are
// the C++ ones); the solver is built from a Params and a label. py/compacta/engines.py sets the keywords a
// script gives on a Params by name, so a field that moves in the struct cannot take another's value.
void bind_relax(py::module_& m) {
    m.attr("DEFAULT_TOLERANCE") = kDefaultTolerance;
    m.def("threads", &threads, "threads of the energy evaluation (1 unless set_threads changed it)");
    m.def("set_threads", &setThreads, py::arg("n"),
          "run the energy evaluation on n >= 1 threads; every result is the same bits for any n");
    using N = NewtonRelaxation;
    py::class_<N, Engine, std::shared_ptr<N>> cls(m, "NewtonRelaxation");
    py::class_<N::Params>(cls, "Params")
        .def(py::init<>())
        .def_readwrite("tol", &N::Params::tol)
        .def_readwrite("max_iterations", &N::Params::maxIterations)
        .def_readwrite("force_threshold", &N::Params::forceThreshold)
        .def_readwrite("max_step", &N::Params::maxStep)
        .def_readwrite("linear_solver", &N::Params::linearSolver)
        .def_readwrite("gauss_newton", &N::Params::gaussNewton)
        .def_readwrite("min_shift", &N::Params::minShift)
        .def_readwrite("fire_after", &N::Params::fireAfter)
        .def_readwrite("line_search", &N::Params::lineSearch);
    defFromParams<N>(cls);
    cls.def_property_readonly("tol", [](const N& n) { return n.params().tol; })
        .def_property_readonly("linear_solver", [](const N& n) { return n.params().linearSolver; });

    bind_fire(m);
    bind_lbfgs(m);
    bind_gradient_flow(m);
}

namespace {
// FireRelaxation: the FIRE minimizer behind the same interface.
void bind_fire(py::module_& m) {
    using F = FireRelaxation;
    py::class_<F, Engine, std::shared_ptr<F>> cls(m, "FireRelaxation");
    py::class_<F::Params>(cls, "Params")
        .def(py::init<>())
        .def_readwrite("tol", &F::Params::tol)
        .def_readwrite("max_iterations", &F::Params::maxIterations)  // None: FireRelaxation.automatic_budget
        .def_readwrite("force_threshold", &F::Params::forceThreshold)
        .def_readwrite("max_step", &F::Params::maxStep)
        .def_readwrite("n_min", &F::Params::nMin)
        .def_readwrite("f_inc", &F::Params::fInc)
        .def_readwrite("f_dec", &F::Params::fDec)
        .def_readwrite("alpha_start", &F::Params::alphaStart)
        .def_readwrite("f_alpha", &F::Params::fAlpha)
        .def_readwrite("dt_scale", &F::Params::dtScale)
        .def_readwrite("dt_max_factor", &F::Params::dtMaxFactor)
        .def_readwrite("dt_min_factor", &F::Params::dtMinFactor)
        .def_readwrite("initial_delay", &F::Params::initialDelay)
        .def_readwrite("stiffness_every", &F::Params::stiffnessEvery)
        .def_readwrite("fire2", &F::Params::fire2)
        .def_readwrite("stall_window", &F::Params::stallWindow);  // None: automatic_stall_window
    defFromParams<F>(cls);
    cls.def_property_readonly("tol", [](const F& f) { return f.params().tol; })
        .def_property_readonly("max_iterations", [](const F& f) { return f.params().maxIterations; })
        .def_static("automatic_budget", &F::automaticBudget, py::arg("particles"))
        .def_property_readonly("stall_window", [](const F& f) { return f.params().stallWindow; })
        .def_static("automatic_stall_window", &F::automaticStallWindow, py::arg("particles"))
        .def_property_readonly("fire2", [](const F& f) { return f.params().fire2; });
}

// LbfgsRelaxation: limited-memory BFGS behind the same interface (the default of compacta compact).
void bind_lbfgs(py::module_& m) {
    using L = LbfgsRelaxation;
    py::class_<L, Engine, std::shared_ptr<L>> cls(m, "LbfgsRelaxation");
    py::class_<L::Params>(cls, "Params")
        .def(py::init<>())
        .def_readwrite("tol", &L::Params::tol)
        .def_readwrite("max_iterations", &L::Params::maxIterations)  // None: LbfgsRelaxation.automatic_budget
        .def_readwrite("force_threshold", &L::Params::forceThreshold)
        .def_readwrite("max_step", &L::Params::maxStep)
        .def_readwrite("memory", &L::Params::memory)
        .def_readwrite("armijo", &L::Params::armijo)
        .def_readwrite("stall_window", &L::Params::stallWindow);
    defFromParams<L>(cls);
    cls.def_property_readonly("tol", [](const L& l) { return l.params().tol; })
        .def_property_readonly("max_iterations", [](const L& l) { return l.params().maxIterations; })
        .def_property_readonly("memory", [](const L& l) { return l.params().memory; })
        .def_static("automatic_budget", &L::automaticBudget, py::arg("particles"));
}

// GradientFlowRelaxation: the overdamped reference path.
void bind_gradient_flow(py::module_& m) {
    using G = GradientFlowRelaxation;
    py::class_<G, Engine, std::shared_ptr<G>> cls(m, "GradientFlowRelaxation");
    py::class_<G::Params>(cls, "Params")
        .def(py::init<>())
        .def_readwrite("tol", &G::Params::tol)
        .def_readwrite("max_iterations", &G::Params::maxIterations)  // None: automatic_budget
        .def_readwrite("force_threshold", &G::Params::forceThreshold)
        .def_readwrite("max_step", &G::Params::maxStep)
        .def_readwrite("dt_scale", &G::Params::dtScale)
        .def_readwrite("stiffness_every", &G::Params::stiffnessEvery)
        .def_readwrite("stall_window", &G::Params::stallWindow);  // None: automatic_stall_window
    defFromParams<G>(cls);
    cls.def_property_readonly("tol", [](const G& g) { return g.params().tol; })
        .def_property_readonly("max_step", [](const G& g) { return g.params().maxStep; })
        .def_static("automatic_budget", &G::automaticBudget, py::arg("particles"))
        .def_static("automatic_stall_window", &G::automaticStallWindow, py::arg("particles"));
}
}  // namespace
