#include "pkg/topology/NeighbourCollider.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/topology/GridNeighbours.hpp"
#include "pkg/topology/PeriodicNeighbours.hpp"
#include "pkg/topology/TriangulationNeighbours.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace compacta {

namespace {
// Default skin over the mean radius. 0.3 rather than 0.1: FIRE moves particles in many small steps, and at
// 0.1 R it rebuilt every ~11 steps (collider 40 % of a jammed 1000-sphere step); 0.3 R cut rebuilds 3x for
// 20 % more candidate pairs (studies/performance.md).
constexpr double defaultSkinFactor = 0.3;

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A scalar that changes when a wall moves: its offset along its normal, or its radius.
double wallOffset(const Wall& w) {
    if (const auto* p = std::get_if<Plane>(&w.shape)) return p->point.dot(p->normal);
    const auto& c = std::get<Cylinder>(w.shape);
    return c.radius + std::abs(c.axis.x()) + std::abs(c.axis.y());
}

double largestOverlap(const std::vector<Sphere>& s, const std::vector<CandidatePair>& pairs) {
    double worst = 0.0;
    for (const auto& c : pairs) {
        const double overlap = s[c.i].radius + s[c.j].radius - (s[c.i].position - s[c.j].position).norm();
        worst = std::max(worst, overlap);
    }
    return worst;
}

bool samePairs(std::vector<CandidatePair> a, const std::vector<CandidatePair>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t k = 0; k < a.size(); ++k)
        if (a[k].i != b[k].i || a[k].j != b[k].j) return false;
    return true;
}

// A periodic cell has no triangulation here (CGAL's periodic one is not used): its centres are wrapped into
// the cell and its pairs found by the wrapped grid, with the image each pair touches through. Returns the
// largest overlap.
double periodicCandidates(Scene& scene, double skin, bool checkBruteForce) {
    if (!scene.walls.empty())
        throw InputError("NeighbourCollider: a periodic scene cannot have walls");
    const PeriodicCell& cell = *scene.cell;
    checkPeriodicCell(cell, scene.spheres, skin);
    for (Sphere& s : scene.spheres) s.position = cell.wrap(s.position);
    PeriodicPairs found = periodicGridPairs(scene.spheres, cell, skin);
    if (checkBruteForce) {
        const PeriodicPairs reference = periodicBruteForcePairs(scene.spheres, cell, skin);
        if (!samePairs(reference.pairs, found.pairs) || reference.images != found.images)
            throw CompactaError("NeighbourCollider: periodic candidates differ from brute force (bug)");
    }
    double worst = 0.0;
    for (std::size_t k = 0; k < found.pairs.size(); ++k) {
        const Sphere &a = scene.spheres[found.pairs[k].i], &b = scene.spheres[found.pairs[k].j];
        const double d = (b.position - a.position + cell.translation(found.images[k])).norm();
        worst = std::max(worst, a.radius + b.radius - d);
    }
    scene.candidates = std::move(found.pairs);
    scene.candidateImages = std::move(found.images);
    return worst;
}
}  // namespace

NeighbourCollider::NeighbourCollider(Params p, std::string label)
    : Collider(std::move(label)), params_(p) {
    checkParameters(p, "NeighbourCollider");
#ifdef COMPACTA_CHECK_COLLIDER
    params_.checkBruteForce = true;
#endif
}

double NeighbourCollider::overlapBound() const {
    // A third centre inside the ball of diameter ij overlaps i or j by >= 0.586 R - 0.707 d_extra, with
    // d_extra <= skin for a candidate; keep a 10 % margin.
    if (minRadius_ <= 0.0) return 0.0;
    return 0.9 * (0.586 - 0.707 * skin_ / minRadius_);
}

bool NeighbourCollider::needsRebuild(const Scene& scene) const {
    if (sceneBuiltFor_ != scene.colliderBuilds) return true;
    if (positionsAtBuild_.size() != scene.spheres.size()) return true;
    const double limit2 = 0.25 * skin_ * skin_;
    for (std::size_t i = 0; i < positionsAtBuild_.size(); ++i)
        if ((scene.spheres[i].position - positionsAtBuild_[i]).squaredNorm() > limit2) return true;
    return false;
}

bool NeighbourCollider::wallsMoved(const Scene& scene) const {
    if (wallOffsetsAtBuild_.size() != scene.walls.size()) return true;
    for (std::size_t w = 0; w < scene.walls.size(); ++w)
        if (std::abs(wallOffset(scene.walls[w]) - wallOffsetsAtBuild_[w]) > 0.5 * skin_) return true;
    return false;
}

bool NeighbourCollider::refresh(Scene& scene) {
    const double start = now();
    bool rebuilt = false;
    if (needsRebuild(scene)) {
        rebuildPairs(scene);
        rebuildWalls(scene);
        rebuilt = true;
    } else if (wallsMoved(scene)) {
        rebuildWalls(scene);
        rebuilt = true;
    }
    if (rebuilt) {
        ++scene.colliderBuilds;
        sceneBuiltFor_ = scene.colliderBuilds;
        stats_.lastBuildSeconds = now() - start;
    }
    stats_.totalSeconds += now() - start;
    return rebuilt;
}

void NeighbourCollider::rebuildPairs(Scene& scene) {
    const auto& spheres = scene.spheres;
    double sumRadius = 0.0;
    minRadius_ = spheres.empty() ? 0.0 : spheres[0].radius;
    for (const Sphere& s : spheres) {
        if (!(s.radius > 0.0) || !s.position.allFinite())
            throw InputError("NeighbourCollider: a sphere has a non-positive radius or a non-finite "
                             "position");
        sumRadius += s.radius;
        minRadius_ = std::min(minRadius_, s.radius);
    }
    skin_ = params_.skin > 0.0 ? params_.skin : (spheres.empty() ? 0.0 : defaultSkinFactor * sumRadius / spheres.size());

    stats_.lastUsedGrid = false;
    stats_.lastFallbackReason.clear();
    if (scene.cell) {
        const double worst = periodicCandidates(scene, skin_, params_.checkBruteForce);
        stats_.maxOverlapRatio = minRadius_ > 0.0 ? worst / minRadius_ : 0.0;
        stats_.lastUsedGrid = true;
        stats_.lastFallbackReason = "periodic cell: wrapped grid search";
        ++stats_.gridBuilds;
    } else if (params_.search == Search::Grid) {
        stats_.lastFallbackReason = "grid search chosen";
    } else {
        TriangulationPairs tri = triangulationPairs(spheres, skin_);
        stats_.hiddenPoints = tri.hiddenPoints;
        stats_.duplicatePoints = tri.duplicatePoints;
        stats_.maxOverlapRatio = minRadius_ > 0.0 ? largestOverlap(spheres, tri.pairs) / minRadius_ : 0.0;
        if (tri.hiddenPoints > 0 || tri.duplicatePoints > 0)
            stats_.lastFallbackReason = "triangulation hid or merged points";
        else if (stats_.maxOverlapRatio > overlapBound())
            stats_.lastFallbackReason = "overlap beyond the triangulation completeness bound";
        else
            scene.candidates = std::move(tri.pairs);
    }
    if (!stats_.lastFallbackReason.empty() && !scene.cell) {
        scene.candidates = gridPairs(spheres, skin_);
        stats_.maxOverlapRatio = minRadius_ > 0.0 ? largestOverlap(spheres, scene.candidates) / minRadius_ : 0.0;
        stats_.lastUsedGrid = true;
        ++stats_.gridBuilds;
    }
    if (params_.checkBruteForce && !scene.cell && !samePairs(bruteForcePairs(spheres, skin_), scene.candidates))
        throw CompactaError("NeighbourCollider: candidate pairs differ from brute force (bug)");

    positionsAtBuild_.resize(spheres.size());
    for (std::size_t i = 0; i < spheres.size(); ++i) positionsAtBuild_[i] = spheres[i].position;
    ++stats_.builds;
}

void NeighbourCollider::rebuildWalls(Scene& scene) {
    scene.wallCandidates.clear();
    // Until the next wall refresh a wall moves by less than skin/2, and a particle by less than skin from
    // where it is now (skin/2 since the pair rebuild, which may have been up to skin/2 ago): two skins of
    // margin keep the list complete.
    for (int w = 0; w < static_cast<int>(scene.walls.size()); ++w)
        for (int i = 0; i < static_cast<int>(scene.spheres.size()); ++i) {
            const Sphere& s = scene.spheres[i];
            if (wallGap(scene.walls[w], s.position).gap < s.radius + 2.0 * skin_) scene.wallCandidates.push_back({i, w});
        }
    wallOffsetsAtBuild_.resize(scene.walls.size());
    for (std::size_t w = 0; w < scene.walls.size(); ++w) wallOffsetsAtBuild_[w] = wallOffset(scene.walls[w]);
    ++stats_.wallBuilds;
}

}  // namespace compacta
