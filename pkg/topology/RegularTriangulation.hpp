#pragma once
// The CGAL regular triangulation of sphere centres weighted by R^2, each vertex carrying its sphere's index:
// the one type behind the candidate search (TriangulationNeighbours.cpp) and the Laguerre cells
// (PowerTriangulation.cpp). Included only by .cpp files: CGAL stays out of the other headers.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

namespace compacta::regular {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<int, Kernel,
                                                               CGAL::Regular_triangulation_vertex_base_3<Kernel>>;
using CellBase = CGAL::Regular_triangulation_cell_base_3<Kernel>;
using Tds = CGAL::Triangulation_data_structure_3<VertexBase, CellBase>;
using Triangulation = CGAL::Regular_triangulation_3<Kernel, Tds>;
using WeightedPoint = Triangulation::Weighted_point;
using BarePoint = Kernel::Point_3;
}  // namespace compacta::regular
