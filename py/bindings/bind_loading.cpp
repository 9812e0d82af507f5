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
    py::class_<P, Engine, std::shared_ptr<P>>(m, "PunchController")
        .def(py::init([](double step, double strain, bool doubleEnded, double targetDensity, double targetPressure,
                         bool affine, bool adaptive, std::string label) {
                 return std::make_shared<P>(P::Params{step, strain, doubleEnded, targetDensity, targetPressure, affine,
                                                      adaptive},
                                            std::move(label));
             }),
             py::arg("step") = 0.0, py::arg("strain") = 0.0, py::arg("double_ended") = false,
             py::arg("target_density") = 0.0, py::arg("target_pressure") = 0.0, py::arg("affine_predictor") = true,
             py::arg("adaptive") = true, py::arg("label") = "")
        .def_property_readonly("done", &P::done)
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
