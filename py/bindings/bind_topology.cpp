#include "bindings.hpp"
#include "ParameterBinding.hpp"

#include "core/Scene.hpp"
#include "core/Errors.hpp"
#include "pkg/topology/GridNeighbours.hpp"
#include "pkg/topology/LaguerreCells.hpp"
#include "pkg/topology/NeighbourCollider.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <array>
#include <memory>

namespace py = pybind11;
using namespace compacta;

namespace {
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

template <class T>
py::array_t<T> arrayOf(const std::vector<T>& v) {
    return py::array_t<T>(static_cast<py::ssize_t>(v.size()), v.data());
}

py::array_t<double> rowsOf(const std::vector<Eigen::Vector3d>& v) {
    py::array_t<double> out({static_cast<py::ssize_t>(v.size()), py::ssize_t{3}});
    auto o = out.mutable_unchecked<2>();
    for (std::size_t i = 0; i < v.size(); ++i)
        for (int a = 0; a < 3; ++a) o(i, a) = v[i][a];
    return out;
}

std::vector<Sphere> spheresOf(const DoubleArray& xyz, const DoubleArray& radii) {
    if (xyz.ndim() != 2 || xyz.shape(1) != 3) throw InputError("Laguerre cells: centres must have shape (N, 3)");
    const py::ssize_t n = xyz.shape(0);
    if (radii.ndim() != 1 || radii.shape(0) != n) throw InputError("Laguerre cells: radii must have shape (N,)");
    auto v = xyz.unchecked<2>();
    auto r = radii.unchecked<1>();
    std::vector<Sphere> spheres(n);
    for (py::ssize_t i = 0; i < n; ++i) spheres[i] = {Eigen::Vector3d(v(i, 0), v(i, 1), v(i, 2)), r(i)};
    return spheres;
}

// The cells as a dict of numpy arrays (py/compacta/stats/laguerre.py wraps it).
py::dict dictOf(const LaguerreCells& cells) {
    const std::vector<char>& hidden = cells.hidden();
    py::dict d;
    d["volume"] = arrayOf(cells.volume());
    d["ball_volume"] = arrayOf(cells.ballVolume());
    d["centroid"] = rowsOf(cells.centroid());
    d["hidden"] = arrayOf(std::vector<std::uint8_t>(hidden.begin(), hidden.end()));
    d["face_start"] = arrayOf(cells.faceStart());
    d["face_label"] = arrayOf(cells.faceLabel());
    d["face_area"] = arrayOf(cells.faceArea());
    d["pore_centre"] = rowsOf(cells.poreCentre());
    d["pore_power"] = arrayOf(cells.porePower());
    d["pore_hole"] = arrayOf(cells.poreHole());
    d["die_volume"] = cells.dieVolume();
    d["triangulation_seconds"] = cells.triangulationSeconds();
    d["cell_seconds"] = cells.cellSeconds();
    return d;
}

py::dict laguerreCells(const DoubleArray& xyz, const DoubleArray& radii, double dieRadius, double lowerZ,
                       double upperZ, int facets, std::pair<double, double> axis) {
    const std::vector<Sphere> spheres = spheresOf(xyz, radii);
    LaguerreCells::Die die;
    die.axis = {axis.first, axis.second};
    die.radius = dieRadius;
    die.lowerZ = lowerZ;
    die.upperZ = upperZ;
    die.facets = facets;
    std::unique_ptr<LaguerreCells> cells;
    {
        py::gil_scoped_release release;
        cells = std::make_unique<LaguerreCells>(spheres, die);
    }
    return dictOf(*cells);
}

py::dict periodicLaguerreCells(const DoubleArray& xyz, const DoubleArray& radii, std::array<double, 3> box) {
    const std::vector<Sphere> spheres = spheresOf(xyz, radii);
    std::unique_ptr<LaguerreCells> cells;
    {
        py::gil_scoped_release release;
        cells = std::make_unique<LaguerreCells>(spheres, Eigen::Vector3d(box[0], box[1], box[2]));
    }
    return dictOf(*cells);
}
}  // namespace

void bind_topology(py::module_& m) {
    m.attr("LAGUERRE_LOWER_PUNCH") = LaguerreCells::kLowerPunch;
    m.attr("LAGUERRE_UPPER_PUNCH") = LaguerreCells::kUpperPunch;
    m.attr("LAGUERRE_DIE_WALL") = LaguerreCells::kDieWall;
    m.def("laguerre_cells", &laguerreCells, py::arg("positions"), py::arg("radii"), py::arg("die_radius"),
          py::arg("lower_z"), py::arg("upper_z"), py::arg("facets") = 1024,
          py::arg("axis") = std::make_pair(0.0, 0.0),
          "Laguerre cells of spheres in a die faceted with `facets` sides (pkg/topology/LaguerreCells.hpp)");
    m.def("laguerre_cells_periodic", &periodicLaguerreCells, py::arg("positions"), py::arg("radii"), py::arg("box"),
          "Laguerre cells of spheres in the periodic cell [0, box) (pkg/topology/LaguerreCells.hpp)");

    using C = NeighbourCollider;
    // With its Params from the Params' one declaration (ParameterBinding.hpp).
    py::class_<C, Collider, std::shared_ptr<C>> cls(m, "NeighbourCollider");
    defDeclaredParams<C>(cls, "NeighbourCollider's parameters");
    // The skin in use (params.skin 0 resolves to 0.3 x the mean radius), in place of the declared field's.
    cls.def_property_readonly("skin", &C::skin)
        .def_property_readonly("overlap_bound", &C::overlapBound)
        .def_property_readonly("stats", [](const C& c) {
            const auto& s = c.stats();
            py::dict d;
            d["builds"] = s.builds;
            d["grid_builds"] = s.gridBuilds;
            d["wall_builds"] = s.wallBuilds;
            d["hidden_points"] = s.hiddenPoints;
            d["duplicate_points"] = s.duplicatePoints;
            d["max_overlap_ratio"] = s.maxOverlapRatio;
            d["last_build_seconds"] = s.lastBuildSeconds;
            d["total_seconds"] = s.totalSeconds;
            d["last_used_grid"] = s.lastUsedGrid;
            d["last_fallback_reason"] = s.lastFallbackReason;
            return d;
        });
}
