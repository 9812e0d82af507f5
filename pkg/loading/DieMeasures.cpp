#include "pkg/loading/DieMeasures.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"

#include <cmath>

namespace compacta {

DieWalls DieWalls::find(const Scene& scene) {
    DieWalls w;
    for (int k = 0; k < static_cast<int>(scene.walls.size()); ++k) {
        const Wall& wall = scene.walls[k];
        const bool plane = std::holds_alternative<Plane>(wall.shape);
        if (wall.name == "lower_punch" && plane) w.lowerPunch = k;
        else if (wall.name == "upper_punch" && plane) w.upperPunch = k;
        else if (wall.name == "die" && !plane) w.die = k;
    }
    return w;
}

double solidVolume(const Scene& scene) {
    double v = 0.0;
    for (const Sphere& s : scene.spheres) v += 4.0 / 3.0 * M_PI * s.radius * s.radius * s.radius;
    return v;
}

namespace {
// Volume of the lens two overlapping spheres share.
double lensVolume(double r1, double r2, double d) {
    const double overlap = r1 + r2 - d;
    if (overlap <= 0.0 || d <= 0.0) return 0.0;
    return M_PI * overlap * overlap * (d * d + 2.0 * d * (r1 + r2) - 3.0 * (r1 - r2) * (r1 - r2)) / (12.0 * d);
}
}  // namespace

DieMeasures measureDie(const Scene& scene) {
    const DieWalls w = DieWalls::find(scene);
    if (!w.hasPunches())
        throw InputError("the scene has no die punches (planes named 'lower_punch' and 'upper_punch')");
    DieMeasures m;
    m.lowerZ = std::get<Plane>(scene.walls[w.lowerPunch].shape).point.z();
    m.upperZ = std::get<Plane>(scene.walls[w.upperPunch].shape).point.z();
    m.punchGap = m.upperZ - m.lowerZ;

    double axialUpper = 0.0, axialLower = 0.0;
    for (const WallContact& c : scene.wallContacts) {
        if (c.wall == w.upperPunch) axialUpper += c.force * std::abs(c.normal.z());
        else if (c.wall == w.lowerPunch) axialLower += c.force * std::abs(c.normal.z());
        else if (c.wall == w.die) m.dieRadialForce += c.force;
    }
    if (w.die < 0) return m;
    const double dieRadius = std::get<Cylinder>(scene.walls[w.die].shape).radius;
    const double area = M_PI * dieRadius * dieRadius;
    m.density = solidVolume(scene) / (area * m.punchGap);
    double lenses = 0.0;
    for (const PairContact& c : scene.pairContacts) {
        const double ri = scene.spheres[c.i].radius, rj = scene.spheres[c.j].radius;
        lenses += lensVolume(ri, rj, ri + rj - c.overlap);
    }
    m.solidFraction = (solidVolume(scene) - lenses) / (area * m.punchGap);
    m.sigmaUpper = axialUpper / area;
    m.sigmaLower = axialLower / area;
    m.diePressure = m.dieRadialForce / (2.0 * M_PI * dieRadius * m.punchGap);
    return m;
}

}  // namespace compacta
