#include "bindings.hpp"

#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/loading/DieMeasures.hpp"
#include "pkg/loading/IsotropicCompression.hpp"
#include "pkg/loading/PeriodicMeasures.hpp"
#include "pkg/loading/PunchController.hpp"
#include "pkg/loading/PunchWithdrawal.hpp"

#include <pybind11/numpy.h>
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
        .def_readwrite("strain_increment", &P::Params::strainIncrement)
        .def_readwrite("double_ended", &P::Params::doubleEnded)
        .def_readwrite("target_density", &P::Params::targetDensity)
        .def_readwrite("target_pressure", &P::Params::targetPressure)
        .def_readwrite("affine_predictor", &P::Params::affinePredictor)
        .def_readwrite("adaptive", &P::Params::adaptive)
        .def_readwrite("jamming_increment", &P::Params::jammingIncrement)
        .def_readwrite("jamming_span", &P::Params::jammingSpan)
        .def_readwrite("jamming_ramp", &P::Params::jammingRamp)
        .def_readwrite("jamming_restart", &P::Params::jammingRestart)
        .def_readwrite("jamming_from", &P::Params::jammingFrom)
        .def_readwrite("unjammed_fraction", &P::Params::unjammedFraction);
    defFromParams<P>(cls);
    cls.def_property_readonly("done", &P::done)
        .def_property_readonly("refinement", &P::refinement)
        .def_property_readonly("in_jamming_schedule", &P::inJammingSchedule)
        .def_property_readonly("schedule_cut_at", &P::scheduleCutAt)
        .def("replay", &P::replay, py::arg("initial_density"), py::arg("density"), py::arg("jammed"),
             py::arg("retries"))
        .def_property_readonly("step", [](const P& p) { return p.params().step; })
        .def_property_readonly("strain_increment", [](const P& p) { return p.params().strainIncrement; })
        .def_property_readonly("target_density", [](const P& p) { return p.params().targetDensity; })
        .def_property_readonly("target_pressure", [](const P& p) { return p.params().targetPressure; });

    using W = PunchWithdrawal;
    py::class_<W, Engine, std::shared_ptr<W>> withdrawal(m, "PunchWithdrawal");
    py::class_<W::Params>(withdrawal, "Params")
        .def(py::init<>())
        .def_readwrite("step", &W::Params::step)
        .def_readwrite("affine_predictor", &W::Params::affinePredictor)
        .def_readwrite("adaptive", &W::Params::adaptive);
    defFromParams<W>(withdrawal);
    withdrawal.def_property_readonly("done", &W::done)
        .def_property_readonly("refinement", &W::refinement)
        .def_property_readonly("step", [](const W& w) { return w.params().step; });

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

    using I = IsotropicCompression;
    py::class_<I, Engine, std::shared_ptr<I>> iso(m, "IsotropicCompression");
    py::class_<I::Params>(iso, "Params")
        .def(py::init<>())
        .def_readwrite("strain", &I::Params::strain)
        .def_readwrite("target_packing_fraction", &I::Params::targetPackingFraction)
        .def_readwrite("target_pressure", &I::Params::targetPressure);
    defFromParams<I>(iso);
    iso.def_property_readonly("done", &I::done)
        .def_property_readonly("strain", [](const I& i) { return i.params().strain; })
        .def_property_readonly("target_packing_fraction", [](const I& i) { return i.params().targetPackingFraction; })
        .def_property_readonly("target_pressure", [](const I& i) { return i.params().targetPressure; });

    m.def(
        "measure_periodic",
        [](Scene& s) {
            ensureContactsEvaluated(s);
            const PeriodicMeasures p = measurePeriodic(s);
            py::array_t<double> stress({py::ssize_t{3}, py::ssize_t{3}});
            auto v = stress.mutable_unchecked<2>();
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) v(r, c) = p.stress(r, c);
            py::dict out;
            out["packing_fraction"] = p.packingFraction;
            out["volume"] = p.volume;
            out["pressure"] = p.pressure;
            out["stress"] = stress;
            out["energy"] = p.energy;
            out["energy_per_particle"] = s.spheres.empty() ? 0.0 : p.energy / s.spheres.size();
            out["contacts"] = p.contacts;
            return out;
        },
        py::arg("scene"));
}
