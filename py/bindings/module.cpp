#include "bindings.hpp"

#include "core/Errors.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_compacta, m) {
    m.doc() = "compacta engine: C++ core bound explicitly; use the 'compacta' Python package";

    // Python exceptions mirror the C++ ones. Translators registered later are tried first, so the base
    // class goes first.
    static py::exception<compacta::CompactaError> base(m, "CompactaError", PyExc_RuntimeError);
    static py::exception<compacta::InputError> input(m, "InputError", PyExc_ValueError);
    static py::exception<compacta::ConvergenceError> convergence(m, "ConvergenceError", base.ptr());
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const compacta::ConvergenceError& e) {
            py::object type = py::reinterpret_borrow<py::object>(convergence.ptr());
            py::object instance = type(e.what());
            instance.attr("step") = e.step();
            instance.attr("residual") = e.residual();
            PyErr_SetObject(convergence.ptr(), instance.ptr());
        } catch (const compacta::InputError& e) {
            // py::exception only creates the Python type: without these the errors would arrive as RuntimeError.
            PyErr_SetString(input.ptr(), e.what());
        } catch (const compacta::CompactaError& e) {
            PyErr_SetString(base.ptr(), e.what());
        }
    });

    bind_core(m);
    bind_contact(m);
    bind_topology(m);
    bind_relax(m);
    bind_loading(m);
    bind_packing(m);
    bind_record(m);
}
