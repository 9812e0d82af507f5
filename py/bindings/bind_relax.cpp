#include "bindings.hpp"
#include "ParameterBinding.hpp"

#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/FireRelaxation.hpp"
#include "pkg/relax/GradientFlowRelaxation.hpp"
#include "pkg/relax/LbfgsRelaxation.hpp"
#include "pkg/relax/NewtonRelaxation.hpp"
#include "pkg/relax/Threads.hpp"

#include <pybind11/stl.h>

namespace py = pybind11;
using namespace compacta;

// Each solver is bound with its Params from the Params' one declaration (ParameterBinding.hpp): a field is a
// property of <Solver>.Params and a read-only property of the solver, and <Solver>.Params.declaration()
// describes them all for py/compacta/parameters.py.
namespace {
// <Solver>.automatic_budget(n) and automatic_stall_window(n): the limits a solver takes when its Params leave
// max_iterations or stall_window unset (None).
template <class Solver, class PyClass>
void defAutomaticLimits(PyClass& cls) {
    cls.def_static("automatic_budget", [](std::size_t n) { return Solver::kLimits.budget(n); }, py::arg("particles"))
        .def_static("automatic_stall_window", [](std::size_t n) { return Solver::kLimits.stallWindow(n); },
                    py::arg("particles"));
}
}  // namespace

void bind_relax(py::module_& m) {
    m.attr("DEFAULT_TOLERANCE") = kDefaultTolerance;
    m.def("threads", &threads, "threads of the energy evaluation (1 unless set_threads changed it)");
    m.def("set_threads", &setThreads, py::arg("n"),
          "run the energy evaluation on n >= 1 threads; every result is the same bits for any n");
    py::class_<NewtonRelaxation, Engine, std::shared_ptr<NewtonRelaxation>> newton(m, "NewtonRelaxation");
    defDeclaredParams<NewtonRelaxation>(newton, "NewtonRelaxation's parameters");

    py::class_<FireRelaxation, Engine, std::shared_ptr<FireRelaxation>> fire(m, "FireRelaxation");
    defDeclaredParams<FireRelaxation>(fire, "FireRelaxation's parameters");
    defAutomaticLimits<FireRelaxation>(fire);

    py::class_<LbfgsRelaxation, Engine, std::shared_ptr<LbfgsRelaxation>> lbfgs(m, "LbfgsRelaxation");
    defDeclaredParams<LbfgsRelaxation>(lbfgs, "LbfgsRelaxation's parameters");
    defAutomaticLimits<LbfgsRelaxation>(lbfgs);

    using G = GradientFlowRelaxation;
    py::class_<G, Engine, std::shared_ptr<G>> flow(m, "GradientFlowRelaxation");
    defDeclaredParams<G>(flow, "GradientFlowRelaxation's parameters");
    defAutomaticLimits<G>(flow);
}
