#pragma once
#include "core/Collider.hpp"
#include "core/Parameters.hpp"

#include <Eigen/Core>
#include <vector>

namespace compacta {

// Candidate pairs within R_i + R_j + skin, from a cell grid (the default) or from the edges of CGAL's regular
// triangulation (weights R^2); wall candidates analytically. They stay complete until some particle has
// moved more than skin/2, so the collider rebuilds only then. Triangulation edges hold every touching pair
// only while overlaps stay below ~0.5 R (doc/architecture.md); past that bound, or when the triangulation
// hides or merges points, the rebuild falls back to the grid and says so in its statistics. A periodic cell
// always uses the wrapped grid.
class NeighbourCollider final : public Collider {
public:
    enum class Search { Grid, Triangulation };
    struct Params {
        double skin = 0.0;           // [m] verlet distance; 0 means 0.3 x the mean radius
        Search search = Search::Grid;  // how candidate pairs are found (the same pairs either way)
        bool checkBruteForce = false;  // compare every rebuild with an O(N^2) search (tests, debug builds)

        // The one declaration of these fields (core/Parameters.hpp); the choices name Search's values in order.
        template <class Visitor>
        static void declare(Visitor& v) {
            v(&Params::skin, "skin", Range::atLeast(0.0), "[m] Verlet distance; 0: 0.3 x the mean radius");
            v(&Params::search, "search", Choices{{"grid", "triangulation"}},
              "how candidate pairs are found: a cell grid or CGAL's regular triangulation (the same pairs)");
            v(&Params::checkBruteForce, "check_brute_force", "compare every rebuild with an O(N^2) search (tests)");
        }
    };
    struct Stats {
        long builds = 0;
        long gridBuilds = 0;         // rebuilds that used the grid fallback
        long wallBuilds = 0;         // wall-candidate refreshes
        int hiddenPoints = 0;        // at the last triangulation
        int duplicatePoints = 0;
        double maxOverlapRatio = 0.0;  // largest gamma / R_min seen at the last rebuild
        double lastBuildSeconds = 0.0;
        double totalSeconds = 0.0;
        bool lastUsedGrid = false;
        std::string lastFallbackReason;
    };

    explicit NeighbourCollider(Params p, std::string label = "");
    bool refresh(Scene& scene) override;
    const char* typeName() const override { return "NeighbourCollider"; }
    const Stats& stats() const { return stats_; }
    const Params& params() const { return params_; }
    double skin() const { return skin_; }
    // Overlap (as a fraction of the smallest radius) below which triangulation edges are provably complete.
    double overlapBound() const;

private:
    bool needsRebuild(const Scene& scene) const;
    void rebuildPairs(Scene& scene);
    void rebuildWalls(Scene& scene);
    bool wallsMoved(const Scene& scene) const;

    Params params_;
    Stats stats_;
    double skin_ = 0.0;
    double minRadius_ = 0.0;
    std::vector<Eigen::Vector3d> positionsAtBuild_;
    std::vector<double> wallOffsetsAtBuild_;
    long sceneBuiltFor_ = -1;  // Scene::colliderBuilds at our last rebuild: detects another collider
};

}  // namespace compacta
