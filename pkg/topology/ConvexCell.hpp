#pragma once
#include <Eigen/Core>

#include <utility>
#include <vector>

namespace compacta {

// A convex polyhedron as a list of planar faces, each a polygon ordered counter-clockwise seen from outside
// and labelled with what bounds it (a neighbour's index, or a negative wall code). It starts as a box and is
// cut by half-spaces n.x <= c; coordinates are relative to the owning particle's centre, so the sphere-in-cell
// volume is taken about the origin. Vertices within `tolerance` of a cutting plane count as on it, which makes
// the degenerate vertices of crystals (four or more cells meeting at a point) come out as one vertex.
class ConvexCell {
public:
    struct Face {
        Eigen::Vector3d normal;  // outward unit normal
        double offset = 0.0;     // normal . x = offset on the face
        int label = 0;
        int first = 0;           // the face's vertices are points[first, first + count)
        int count = 0;
    };

    // The box [lo, hi] with its six faces labelled in order -x, +x, -y, +y, -z, +z.
    void resetBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const int labels[6], double tolerance);

    // Keeps the part with normal . x <= offset (normal of unit length); the new face gets `label`.
    // Returns false when the plane does not cut the cell (nothing changes).
    bool cut(const Eigen::Vector3d& normal, double offset, int label);

    bool empty() const { return faces_.empty(); }
    const std::vector<Face>& faces() const { return faces_; }
    const Eigen::Vector3d& point(int k) const { return points_[k]; }

    double volume() const;
    Eigen::Vector3d centroid() const;  // NaN-free: the origin for an empty cell
    double faceArea(const Face& f) const;
    // Volume of the ball of radius r about the origin inside the cell (exact, signed cones over every face).
    double ballVolume(double r) const;

    // The area per label (faces of one label, as the facets of a wall, add up), in label order, leaving out
    // the labels whose area is at most `smallest`.
    void labelledAreas(double smallest, std::vector<std::pair<int, double>>& out) const;

    // Every vertex of the cell (each face's, so shared vertices repeat).
    const std::vector<Eigen::Vector3d>& points() const { return points_; }

private:
    void closeCap(const Eigen::Vector3d& normal, double offset, int label);

    std::vector<Face> faces_, scratchFaces_;
    std::vector<Eigen::Vector3d> points_, scratchPoints_, cap_;
    std::vector<double> distance_;
    double tolerance_ = 0.0;
};

// Volume of the ball of radius r about the origin inside the cone from the origin over the right triangle of
// the plane z = h with vertices (0, 0, h), (d, 0, h), (d, s, h): h, d, s >= 0. The closed form behind
// ConvexCell::ballVolume, exposed for its test.
double ballRightTriangleCone(double r, double h, double d, double s);
// The solid angle of that triangle seen from the origin.
double rightTriangleSolidAngle(double h, double d, double s);

}  // namespace compacta
