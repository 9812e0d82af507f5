#include "bindings.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/record/Hdf5Recorder.hpp"
#include "law_classes.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

namespace py = pybind11;
using namespace compacta;

// Storakers' k and c2 (SPEC 2's constants), beyond what every law's class has.
template <>
void law_classes::bindExtras<StorakersPlastic>(py::class_<StorakersPlastic>& c) {
    c.def_property_readonly("k", &StorakersPlastic::k, "3 6^(-1/m)")
        .def_property_readonly("c2", &StorakersPlastic::c2, "1.43 exp(-0.97/m)");
}

namespace {
template <class Contact, class Fill>
py::dict contactColumns(const std::vector<Contact>& contacts, bool history, Fill fill) {
    const auto n = static_cast<py::ssize_t>(contacts.size());
    py::array_t<int> a(n), b(n);
    py::array_t<double> overlap(n), force(n), radius(n), normal({n, py::ssize_t{3}});
    auto av = a.mutable_unchecked<1>();
    auto bv = b.mutable_unchecked<1>();
    auto ov = overlap.mutable_unchecked<1>();
    auto fv = force.mutable_unchecked<1>();
    auto rv = radius.mutable_unchecked<1>();
    auto nv = normal.mutable_unchecked<2>();
    for (py::ssize_t k = 0; k < n; ++k) {
        fill(contacts[k], av(k), bv(k), ov(k), rv(k));
        fv(k) = contacts[k].force;
        for (int d = 0; d < 3; ++d) nv(k, d) = contacts[k].normal[d];
    }
    py::dict out;
    out["first"] = a;
    out["second"] = b;
    out["overlap"] = overlap;
    out["force"] = force;
    out["contact_radius"] = radius;
    out["normal"] = normal;
    if (history) {  // the law's per-contact state, as the recorder's column of the same name
        py::array_t<double> maxOverlap(n);
        auto mv = maxOverlap.mutable_unchecked<1>();
        for (py::ssize_t k = 0; k < n; ++k) mv(k) = contacts[k].maxOverlap;
        out[Hdf5Recorder::historyColumn] = maxOverlap;
    }
    return out;
}

py::dict pairContacts(Scene& s) {
    ensureContactsEvaluated(s);
    const ContactModel& model = contactModelOf(s);
    py::dict d = contactColumns(s.pairContacts, model.hasHistory(),
                                [&](const PairContact& c, int& i, int& j, double& o, double& a) {
        i = c.i;
        j = c.j;
        o = c.overlap;
        a = model.pairWithHistory(s.spheres[c.i].radius, s.spheres[c.j].radius, c.maxOverlap).contactRadius(c.overlap);
    });
    d["i"] = d.attr("pop")("first");
    d["j"] = d.attr("pop")("second");
    return d;
}

py::dict wallContacts(Scene& s) {
    ensureContactsEvaluated(s);
    const ContactModel& model = contactModelOf(s);
    py::dict d = contactColumns(s.wallContacts, model.hasHistory(),
                                [&](const WallContact& c, int& i, int& w, double& o, double& a) {
        i = c.particle;
        w = c.wall;
        o = 2.0 * c.delta;
        a = model.wallWithHistory(s.spheres[c.particle].radius, s.walls[c.wall], c.maxOverlap)
                .contactRadius(2.0 * c.delta);
    });
    d["particle"] = d.attr("pop")("first");
    d["wall"] = d.attr("pop")("second");
    return d;
}
}  // namespace

void bind_contact(py::module_& m) {
    py::class_<PowerLaw>(m, "PowerLaw", "F = C gamma^p, a^2 = A gamma: one contact kind of a law")
        .def_readonly("coefficient", &PowerLaw::coefficient)
        .def_readonly("exponent", &PowerLaw::exponent)
        .def_readonly("area_factor", &PowerLaw::areaFactor)
        .def("force", py::vectorize(&PowerLaw::force), py::arg("gamma"))
        .def("stiffness", py::vectorize(&PowerLaw::stiffness), py::arg("gamma"))
        .def("energy", py::vectorize(&PowerLaw::energy), py::arg("gamma"))
        .def("contact_radius", py::vectorize(&PowerLaw::contactRadius), py::arg("gamma"));

    law_classes::bindParameters<ElasticUnloading>(m).def_property_readonly(
        "pair_modulus", &ElasticUnloading::pairModulus, "E* of a sphere pair [Pa]");

    py::class_<UnloadingLaw>(m, "UnloadingLaw",
                             "one contact of a plastic law with elastic unloading, for its largest overlap gamma_max")
        .def_property_readonly("max_overlap", &UnloadingLaw::maxOverlap)
        .def_property_readonly("residual_overlap", &UnloadingLaw::residualOverlap)
        .def_property_readonly("max_force", &UnloadingLaw::maxForce)
        .def("force", py::vectorize(&UnloadingLaw::force), py::arg("gamma"))
        .def("stiffness", py::vectorize(&UnloadingLaw::stiffness), py::arg("gamma"))
        .def("energy", py::vectorize(&UnloadingLaw::energy), py::arg("gamma"))
        .def("contact_radius", py::vectorize(&UnloadingLaw::contactRadius), py::arg("gamma"));

    law_classes::bindLaws(m);
    m.def("contact_laws", &law_classes::describeLaws,
          "every registered contact law: name, class, summary, parameters (keyword, attribute, doc, unit, default, "
          "range, stiffness) and the parameters of its elastic unloading (None for a law without one)");
    m.def(
        "set_contact_law",
        [](Scene& s, const py::object& law, bool dieCurvature) {
            setContactModel(s, ContactModel{law_classes::lawOf(law), dieCurvature});
        },
        py::arg("scene"), py::arg("law"), py::arg("die_curvature") = false);
    m.def(
        "wall_law",
        [](const Scene& s, double radius, int wall) {
            if (wall < 0 || wall >= static_cast<int>(s.walls.size())) throw InputError("no such wall");
            return contactModelOf(s).wall(radius, s.walls[wall]);
        },
        py::arg("scene"), py::arg("radius"), py::arg("wall"));
    m.def("evaluate_contacts", &evaluateContacts, py::arg("scene"));
    m.def("pair_contacts", &pairContacts, py::arg("scene"));
    m.def("wall_contacts", &wallContacts, py::arg("scene"));
}
