#include "bindings.hpp"

#include "core/Errors.hpp"
#include "pkg/record/Hdf5Recorder.hpp"

#include <pybind11/stl.h>

namespace py = pybind11;
using namespace compacta;

void bind_record(py::module_& m) {
    using R = Hdf5Recorder;
    // Params bound once by field name (as the engines'); py/compacta/engines.py sets them by name.
    py::class_<R, Engine, std::shared_ptr<R>> cls(m, "Hdf5Recorder");
    py::class_<R::Params>(cls, "Params")
        .def(py::init<>())
        .def_readwrite("path", &R::Params::path)
        .def_readwrite("fields", &R::Params::fields)
        .def_readwrite("numbers", &R::Params::numbers)
        .def_readwrite("texts", &R::Params::texts)
        .def_readwrite("append", &R::Params::append);
    cls.def(py::init([](const R::Params& p, long every, std::string label) {
                if (every < 1) throw InputError("Hdf5Recorder: every must be >= 1");
                return std::make_shared<R>(p, std::move(label), Trigger::every(every));
            }),
            py::arg("params"), py::arg("every"), py::arg("label") = "")
        .def_property_readonly("params", [](const R& r) { return r.params(); })
        .def_property_readonly("records", &R::records)
        .def_property_readonly("path", [](const R& r) { return r.params().path; })
        .def_property_readonly("fields", [](const R& r) { return r.params().fields; })
        .def("close", &R::close)
        .def("set_scene_parameters", &R::setSceneParameters, py::arg("numbers"), py::arg("texts"),
             "the /parameters attributes the scene's engines and bed describe (compacta.settings), written before "
             "the recorder's own parameters; without effect once the file is open");
    m.attr("RECORDER_FIELDS") = R::knownFields();
    m.attr("CONTACT_HISTORY_COLUMN") = std::string(R::historyColumn);
}
