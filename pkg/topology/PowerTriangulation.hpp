#pragma once
#include "core/Sphere.hpp"
#include "pkg/topology/ConvexCell.hpp"

#include <Eigen/Core>

#include <utility>
#include <vector>

namespace compacta {

// The CGAL regular triangulation of sphere centres weighted by R^2 (as the candidate search of
// TriangulationNeighbours.cpp), kept as what the Laguerre cells need: each sphere's neighbours (the spheres
// whose power cells share a face with its own), the spheres the weights hide, and the finite tetrahedra's
// orthocentres (the pores). The spheres must have distinct centres.
class PowerTriangulation {
public:
    struct Tetrahedron {
        Eigen::Vector3d centre;  // the orthocentre: the centre of the sphere orthogonal to the four
        double power = 0.0;      // |c - x_i|^2 - R_i^2, the same for its four spheres
        double hole = 0.0;       // min over the four of |c - x_i| - R_i
    };

    explicit PowerTriangulation(const std::vector<Sphere>& spheres);

    bool hidden(int i) const { return hidden_[i] != 0; }
    const std::vector<Tetrahedron>& tetrahedra() const { return tetrahedra_; }

    // Cuts `cell` (coordinates relative to sphere i's centre) by the radical plane with each neighbour j,
    // 2 x.d = |d|^2 + R_i^2 - R_j^2 with d = x_j - x_i, nearest plane first so later ones mostly miss; the
    // face is labelled label[j] (j itself when label is empty).
    void cutByNeighbours(ConvexCell& cell, int i, const std::vector<Sphere>& spheres, const std::vector<int>& label,
                         std::vector<std::pair<double, int>>& scratch) const;

private:
    std::vector<int> start_, adjacent_;  // neighbours of i: adjacent_[start_[i] .. start_[i + 1])
    std::vector<char> hidden_;
    std::vector<Tetrahedron> tetrahedra_;
};

}  // namespace compacta
