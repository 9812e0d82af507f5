#include "bindings.hpp"
#include "ParameterBinding.hpp"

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
    // Each engine with its Params from the Params' one declaration (ParameterBinding.hpp).
    using P = PunchController;
    py::class_<P, Engine, std::shared_ptr<P>> cls(m, "PunchController");
    defDeclaredParams<P>(cls, "PunchController's parameters; the defaults are the reference path's");
    cls.def_property_readonly("done", &P::done)
        .def_property_readonly("refinement", &P::refinement)
        .def_property_readonly("in_jamming_schedule", &P::inJammingSchedule)
        .def_property_readonly("schedule_cut_at", &P::scheduleCutAt)
        .def("replay", &P::replay, py::arg("initial_density"), py::arg("density"), py::arg("jammed"),
             py::arg("retries"));

    using W = PunchWithdrawal;
    py::class_<W, Engine, std::shared_ptr<W>> withdrawal(m, "PunchWithdrawal");
    defDeclaredParams<W>(withdrawal, "PunchWithdrawal's parameters");
    withdrawal.def_property_readonly("done", &W::done).def_property_readonly("refinement", &W::refinement);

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
    defDeclaredParams<I>(iso, "IsotropicCompression's parameters");
    iso.def_property_readonly("done", &I::done);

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
