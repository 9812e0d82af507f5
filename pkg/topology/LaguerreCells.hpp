#pragma once
#include "core/Sphere.hpp"
#include "pkg/topology/ConvexCell.hpp"

#include <Eigen/Core>

#include <utility>
#include <vector>

namespace compacta {

// The Laguerre (power, radical Voronoi) cells of spheres in a cylindrical die, from the CGAL regular
// triangulation of the centres weighted by R^2 (its edges are exactly the pairs whose cells share a face).
//
// The die is bounded exactly by its two punch planes; its wall is the regular polygon of `facets` sides
// inscribed in the circle (vertices at angles 2 pi k / facets), so the cells tile the prism of volume
// (facets / 2) R_die^2 sin(2 pi / facets) (z_up - z_low), short of the cylinder by the relative amount
// 1 - facets sin(2 pi / facets) / (2 pi) ~ 2 pi^2 / (3 facets^2) (6.3e-6 at the default 1024).
// Each cell is the die's bounding box cut by the radical planes of its triangulation neighbours (nearest
// first), then by the facets whose angular sector it reaches (doc/statistics.md, "Laguerre cells").
//
// In a periodic cell [0, L) (Scene::cell) the centres are wrapped in, their images within a margin of the
// faces join the triangulation, and each sphere's cell is cut by its neighbours (an image's face labelled
// with the sphere it is an image of); the margin doubles until every cell and pore is provably complete (no
// missing sphere could cut it: all centres within sqrt(pi(v) + R_max^2) of each vertex v are present).
class LaguerreCells {
public:
    struct Die {
        Eigen::Vector2d axis = Eigen::Vector2d::Zero();
        double radius = 0.0;
        double lowerZ = 0.0, upperZ = 0.0;
        int facets = 1024;
    };
    // Face labels for the walls (a neighbour's face is labelled with its index >= 0).
    static constexpr int kLowerPunch = -1, kUpperPunch = -2, kDieWall = -3;

    // Throws InputError for a bad die, a non-finite or negative radius, a centre outside the faceted die,
    // or two centres that coincide (their cells are not defined).
    LaguerreCells(const std::vector<Sphere>& spheres, const Die& die);
    // A triply periodic orthorhombic cell of edge lengths `box`; centres anywhere (they are wrapped).
    LaguerreCells(const std::vector<Sphere>& spheres, const Eigen::Vector3d& box);

    double dieVolume() const { return domainVolume_; }  // the faceted prism, or the periodic cell, they tile

    const std::vector<double>& volume() const { return volume_; }
    const std::vector<Eigen::Vector3d>& centroid() const { return centroid_; }
    // Volume of each sphere inside its own cell. In a power diagram a neighbour's material on this side of
    // the radical plane lies inside this sphere too, so this is the union of the spheres within the cell.
    const std::vector<double>& ballVolume() const { return ballVolume_; }
    // No cell inside the die: the weights hide the sphere (its power cell is empty), or its power cell lies
    // beyond a wall (a small sphere pressed on a punch by larger ones). Volume 0, no faces.
    const std::vector<char>& hidden() const { return hidden_; }

    // Faces of cell i: faceStart[i] .. faceStart[i + 1] into faceLabel (neighbour index or wall code) and
    // faceArea. Faces smaller than 1e-12 of the cell's V^(2/3) are left out (the touching points of a
    // degenerate crystal).
    const std::vector<int>& faceStart() const { return faceStart_; }
    const std::vector<int>& faceLabel() const { return faceLabel_; }
    const std::vector<double>& faceArea() const { return faceArea_; }

    // Pores: the orthocentre of every finite weighted Delaunay tetrahedron inside the die (the centre of the
    // sphere orthogonal to its four spheres) and its power, |c - x_i|^2 - R_i^2: the orthoradius squared,
    // negative where the four spheres overlap over the centre.
    const std::vector<Eigen::Vector3d>& poreCentre() const { return poreCentre_; }
    const std::vector<double>& porePower() const { return porePower_; }
    // The hole: min over the four spheres of |c - x_i| - R_i, the largest sphere about the orthocentre that
    // overlaps none of them (FCC: 0.225 R in a tetrahedral hole, 0.414 R in an octahedral one; negative when
    // the centre lies inside one of them).
    const std::vector<double>& poreHole() const { return poreHole_; }

    double triangulationSeconds() const { return triangulationSeconds_; }
    double cellSeconds() const { return cellSeconds_; }

private:
    // Volume, centroid, sphere volume and faces of cell i from its clipped polyhedron (relative to x_i).
    void store(int i, const ConvexCell& cell, const Sphere& sphere, std::vector<std::pair<int, double>>& faces);
    void collectFaces(const std::vector<std::vector<std::pair<int, double>>>& faces);
    // One attempt of the periodic construction with images within `margin`; false when it was not enough.
    bool periodicAttempt(const std::vector<Sphere>& spheres, const Eigen::Vector3d& box, double margin);

    double domainVolume_ = 0.0;
    std::vector<double> volume_, ballVolume_, faceArea_, porePower_, poreHole_;
    std::vector<Eigen::Vector3d> centroid_, poreCentre_;
    std::vector<char> hidden_;
    std::vector<int> faceStart_, faceLabel_;
    double triangulationSeconds_ = 0.0, cellSeconds_ = 0.0;
};

}  // namespace compacta
