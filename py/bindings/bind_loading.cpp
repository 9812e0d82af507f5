#include "bindings.hpp"

#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/loading/DieMeasures.hpp"
#include "pkg/loading/PunchController.hpp"

#include <pybind11/stl.h>

namespace py = pybind11;
using namespace compacta;

void bind_loading(py::module_& m) {
    using P = PunchController;
    // Params bound once by field name (as the solvers' in bind_relax.cpp); py/compacta/engines.py forwards
    // keywords to it.
    py::class_<P, Engine, std::shared_ptr<P>> cls(m, "PunchController");
    py::class_<P::Params>(cls, "Params")
        .def(py::init<>())
        .def_readwrite("step", &P::Params::step)
        .def_readwrite("strain", &P::Params::strain)
        .def_readwrite("double_ended", &P::Params::doubleEnded)
        .def_readwrite("target_density", &P::Params::targetDensity)
        .def_readwrite("target_pressure", &P::Params::targetPressure)
        .def_readwrite("affine_predictor", &P::Params::affinePredictor)
        .def_readwrite("adaptive", &P::Params::adaptive);
    defFromParams<P>(cls);
    cls.def_property_readonly("done", &P::done)
        .def_property_readonly("refinement", &P::refinement)
        .def_property_readonly("step", [](const P& p) { return p.params().step; })
        .def_property_readonly("strain", [](const P& p) { return p.params().strain; })
        .def_property_readonly("target_density", [](const P& p) { return p.params().targetDensity; })
        .def_property_readonly("target_pressure", [](const P& p) { return p.params().targetPressure; });

    m.def(
        "measure_die",
        [](Scene& s) {
            ensureContactsEvaluated(s);
            const DieMeasures d = measureDie(s);
            py::dict out;
            out["density"] = d.density;
            out["solid_fraction"] = d.solidFraction;
            out["punch_gap"] = d.punchGap;
            out["upper_punch_z"] = d.upperZ;
            out["lower_punch_z"] = d.lowerZ;
            out["sigma_upper"] = d.sigmaUpper;
            out["sigma_lower"] = d.sigmaLower;
            out["die_radial_force"] = d.dieRadialForce;
            out["die_pressure"] = d.diePressure;
            return out;
        },
        py::arg("scene"));
}
