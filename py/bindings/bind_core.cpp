#include "bindings.hpp"

#include "core/Collider.hpp"
#include "core/Errors.hpp"
#include "core/Scene.hpp"

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <array>

namespace py = pybind11;
using namespace compacta;

namespace {
// Lets a script define an engine in Python (a YADE PyRunner): subclass Engine and override run(scene).
class PythonEngine : public Engine {
public:
    using Engine::Engine;
    void run(Scene& scene) override { PYBIND11_OVERRIDE_PURE(void, Engine, run, scene); }
    const char* typeName() const override { return "PythonEngine"; }
};

py::array_t<double> positionsOf(const Scene& s) {
    py::array_t<double> out({static_cast<py::ssize_t>(s.spheres.size()), py::ssize_t{3}});
    auto v = out.mutable_unchecked<2>();
    for (std::size_t i = 0; i < s.spheres.size(); ++i)
        for (int d = 0; d < 3; ++d) v(i, d) = s.spheres[i].position[d];
    return out;
}

void setPositions(Scene& s, const py::array_t<double, py::array::c_style | py::array::forcecast>& xyz) {
    if (xyz.ndim() != 2 || xyz.shape(1) != 3 || static_cast<std::size_t>(xyz.shape(0)) != s.spheres.size())
        throw InputError("positions must be an array of shape (" + std::to_string(s.spheres.size()) + ", 3)");
    auto v = xyz.unchecked<2>();
    for (std::size_t i = 0; i < s.spheres.size(); ++i) {
        const Eigen::Vector3d p(v(i, 0), v(i, 1), v(i, 2));
        if (!p.allFinite()) throw InputError("positions must be finite (row " + std::to_string(i) + ")");
        s.spheres[i].position = p;
    }
}

void addSpheres(Scene& s, const py::array_t<double, py::array::c_style | py::array::forcecast>& xyz,
                const py::array_t<double, py::array::c_style | py::array::forcecast>& radii) {
    if (xyz.ndim() != 2 || xyz.shape(1) != 3) throw InputError("sphere centres must have shape (N, 3)");
    const py::ssize_t n = xyz.shape(0);
    if (radii.ndim() != 1 || (radii.shape(0) != n && radii.shape(0) != 1))
        throw InputError("radii must have shape (N,) or (1,)");
    auto v = xyz.unchecked<2>();
    auto r = radii.unchecked<1>();
    s.spheres.reserve(s.spheres.size() + n);
    for (py::ssize_t i = 0; i < n; ++i) {
        const double radius = r(radii.shape(0) == 1 ? 0 : i);
        const Eigen::Vector3d p(v(i, 0), v(i, 1), v(i, 2));
        if (!(radius > 0.0) || !std::isfinite(radius))
            throw InputError("sphere " + std::to_string(i) + ": radius must be positive and finite");
        if (!p.allFinite()) throw InputError("sphere " + std::to_string(i) + ": centre must be finite");
        s.spheres.push_back({p, radius});
    }
}

// Plain arrays at the Python boundary: the Eigen casters trip a GCC -Wmaybe-uninitialized false positive.
using Xyz = std::array<double, 3>;
Eigen::Vector3d vec(const Xyz& a) { return {a[0], a[1], a[2]}; }
py::tuple tup(const Eigen::Vector3d& v) { return py::make_tuple(v.x(), v.y(), v.z()); }

Eigen::Vector3d unitNormal(const Eigen::Vector3d& n) {
    const double len = n.norm();
    if (!(len > 0.0) || !n.allFinite()) throw InputError("a plane normal must be a finite non-zero vector");
    return n / len;
}

py::dict relaxationDict(const RelaxationStats& s) {
    py::dict d;
    d["converged"] = s.converged;
    d["jammed"] = s.jammed;
    d["iterations"] = s.iterations;
    d["energy_evaluations"] = s.energyEvaluations;
    d["linear_solves"] = s.linearSolves;
    d["cg_iterations"] = s.cgIterations;
    d["fire_iterations"] = s.fireIterations;
    d["residual"] = s.residual;
    d["mean_force"] = s.meanForce;
    d["max_overlap_ratio"] = s.maxOverlapRatio;
    d["collider_rebuilds"] = s.colliderRebuilds;
    d["seconds"] = s.seconds;
    d["assembly_seconds"] = s.assemblySeconds;
    d["factor_seconds"] = s.factorSeconds;
    d["linear_solve_seconds"] = s.solveSeconds;
    d["collider_seconds"] = s.colliderSeconds;
    return d;
}

// While a scene runs for a call from the interpreter's main thread, its solvers poll the interpreter's signal
// handlers (Scene::pollInterrupt), so Ctrl-C and the launcher's SIGTERM handler stop a step that runs for
// minutes instead of waiting for it to end. Other threads cannot receive Python signals: no poll there.
class InterruptScope {
public:
    explicit InterruptScope(Scene& scene) : scene_(scene) {
        const auto main = py::module_::import("threading").attr("main_thread")().attr("ident");
        if (main.is_none() || PyThread_get_thread_ident() != main.cast<unsigned long>()) return;
        scene_.interruptPoll = [] {
            py::gil_scoped_acquire gil;
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // KeyboardInterrupt, usually
        };
    }
    ~InterruptScope() { scene_.interruptPoll = nullptr; }
    InterruptScope(const InterruptScope&) = delete;
    InterruptScope& operator=(const InterruptScope&) = delete;

private:
    Scene& scene_;
};

py::dict wallDict(const Wall& w) {
    py::dict d;
    d["name"] = w.name;
    if (const auto* p = std::get_if<Plane>(&w.shape)) {
        d["kind"] = "plane";
        d["point"] = tup(p->point);
        d["normal"] = tup(p->normal);
    } else {
        const auto& c = std::get<Cylinder>(w.shape);
        d["kind"] = "cylinder";
        d["axis"] = py::make_tuple(c.axis.x(), c.axis.y());
        d["radius"] = c.radius;
    }
    return d;
}
}  // namespace

void bind_core(py::module_& m) {
    py::class_<Engine, PythonEngine, std::shared_ptr<Engine>>(m, "Engine")
        .def(py::init<std::string>(), py::arg("label") = "")
        .def("run", &Engine::run, py::arg("scene"))
        .def_readwrite("label", &Engine::label)
        .def_property_readonly("type_name", &Engine::typeName)
        .def_property(
            "every", [](const Engine& e) { return e.when.period(); },
            [](Engine& e, long period) {
                if (period < 1) throw InputError("every must be >= 1");
                e.when = Trigger::every(period);
            });

    py::class_<Collider, Engine, std::shared_ptr<Collider>>(m, "Collider")
        .def("refresh", &Collider::refresh, py::arg("scene"));

    py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene")
        .def(py::init<>())
        .def_property_readonly("step", &Scene::step)
        .def("resume_at", &Scene::resumeAt, py::arg("step"))
        .def_property_readonly("n_particles", [](const Scene& s) { return s.spheres.size(); })
        .def_property("positions", &positionsOf, &setPositions, "sphere centres, (N, 3) [m]")
        .def_property_readonly("radii",
                               [](const Scene& s) {
                                   std::vector<double> r;
                                   for (const auto& sp : s.spheres) r.push_back(sp.radius);
                                   return py::array_t<double>(r.size(), r.data());
                               })
        .def("add_spheres", &addSpheres, py::arg("centres"), py::arg("radii"))
        .def(
            "add_plane",
            [](Scene& s, const std::string& name, const Xyz& pointXyz, const Xyz& normal) {
                const Eigen::Vector3d point = vec(pointXyz);
                if (!point.allFinite()) throw InputError("plane '" + name + "': point must be finite");
                s.walls.push_back({name, Plane{point, unitNormal(vec(normal))}});
                return s.walls.size() - 1;
            },
            py::arg("name"), py::arg("point"), py::arg("normal"))
        .def(
            "add_cylinder",
            [](Scene& s, const std::string& name, const std::array<double, 2>& axisXy, double radius) {
                const Eigen::Vector2d axis(axisXy[0], axisXy[1]);
                if (!(radius > 0.0) || !std::isfinite(radius) || !axis.allFinite())
                    throw InputError("cylinder '" + name + "': radius must be positive and axis finite");
                s.walls.push_back({name, Cylinder{axis, radius}});
                return s.walls.size() - 1;
            },
            py::arg("name"), py::arg("axis"), py::arg("radius"))
        .def_property_readonly("walls",
                               [](const Scene& s) {
                                   py::list out;
                                   for (const auto& w : s.walls) out.append(wallDict(w));
                                   return out;
                               })
        .def(
            "set_plane_point",
            [](Scene& s, int wall, const Xyz& point) {
                if (wall < 0 || wall >= static_cast<int>(s.walls.size()) ||
                    !std::holds_alternative<Plane>(s.walls[wall].shape))
                    throw InputError("wall " + std::to_string(wall) + " is not a plane of this scene");
                std::get<Plane>(s.walls[wall].shape).point = vec(point);
            },
            py::arg("wall"), py::arg("point"))
        .def_property(
            "cell",
            [](const Scene& s) -> py::object {
                if (!s.cell) return py::none();
                return tup(s.cell->lengths);
            },
            [](Scene& s, const std::optional<Xyz>& lengths) {
                if (lengths) {
                    const Eigen::Vector3d l = vec(*lengths);
                    if (!l.allFinite() || !(l.minCoeff() > 0.0))
                        throw InputError("cell: the periodic lengths (Lx, Ly, Lz) must be positive and finite [m]");
                    if (!s.walls.empty()) throw InputError("cell: a periodic scene cannot have walls");
                    s.cell = PeriodicCell{l};
                } else {
                    s.cell.reset();
                }
                // The candidate lists no longer describe the scene: the collider rebuilds, the laws rebind.
                s.candidates.clear();
                s.candidateImages.clear();
                s.contactsStep = -1;
                ++s.colliderBuilds;
            },
            "triply periodic cell lengths (Lx, Ly, Lz) [m], or None (a walled scene)")
        .def_readwrite("_engines", &Scene::engines)
        .def(
            "advance",
            [](Scene& s) {
                InterruptScope interrupts(s);
                return s.advance();
            },
            "run one pass of the engine list; False if an engine stopped the run")
        .def(
            "run",
            [](Scene& s, long steps) {
                InterruptScope interrupts(s);
                py::gil_scoped_release release;
                s.run(steps);
            },
            py::arg("steps"))
        .def(
            "run_until",
            [](Scene& s, const std::function<bool(const Scene&)>& predicate, long maxSteps) {
                InterruptScope interrupts(s);
                return s.runUntil(predicate, maxSteps);
            },
            py::arg("predicate"), py::arg("max_steps") = 1000000)
        .def_property_readonly("stop_requested", &Scene::stopRequested)
        .def_property_readonly("interrupted", &Scene::interrupted,
                               "True once an interrupt (Ctrl-C) stopped a step before it finished")
        .def_property_readonly("candidate_images",
                               [](const Scene& s) {
                                   const auto n = static_cast<py::ssize_t>(s.candidateImages.size());
                                   py::array_t<int> out({n, py::ssize_t{3}});
                                   auto v = out.mutable_unchecked<2>();
                                   for (std::size_t k = 0; k < s.candidateImages.size(); ++k)
                                       for (int d = 0; d < 3; ++d) v(k, d) = static_cast<int>(s.candidateImages[k][d]);
                                   return out;
                               })
        .def_property_readonly("n_candidates", [](const Scene& s) { return s.candidates.size(); })
        .def_property_readonly("n_wall_candidates", [](const Scene& s) { return s.wallCandidates.size(); })
        .def_property_readonly("candidate_pairs",
                               [](const Scene& s) {
                                   py::array_t<int> out({static_cast<py::ssize_t>(s.candidates.size()), py::ssize_t{2}});
                                   auto v = out.mutable_unchecked<2>();
                                   for (std::size_t k = 0; k < s.candidates.size(); ++k) {
                                       v(k, 0) = s.candidates[k].i;
                                       v(k, 1) = s.candidates[k].j;
                                   }
                                   return out;
                               })
        .def_property_readonly("relaxation", [](const Scene& s) { return relaxationDict(s.relaxation); })
        .def_property_readonly("step_retries", [](const Scene& s) { return s.stepRetries; })
        .def_property_readonly("contact_resolution", [](const Scene& s) { return s.contactResolution; },
                               "gamma/(2R) below which this step's state counts as unjammed (set by the punch)")
        .def_property(
            "max_step_retries", [](const Scene& s) { return s.maxStepRetries; },
            [](Scene& s, int n) {
                if (n < 0) throw InputError("max_step_retries must be >= 0");
                s.maxStepRetries = n;
            })
        .def_property_readonly("contacts_step", [](const Scene& s) { return s.contactsStep; });
}
