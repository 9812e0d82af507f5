#pragma once
#include "core/Sphere.hpp"

#include <vector>

namespace compacta {

// For each sphere, the index of the first earlier sphere whose centre is the same point (every coordinate
// equal, so 0 and -0 are one), or -1. Both users of a CGAL triangulation of the centres need it, as CGAL keeps
// one vertex of a repeated point: the collider skips the repeats and counts them, the Laguerre cells refuse
// them (the two cells would not be defined).
std::vector<int> sameCentreAs(const std::vector<Sphere>& spheres);

}  // namespace compacta
