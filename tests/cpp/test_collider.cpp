// NeighbourCollider: the candidate set must contain every overlapping pair a brute-force search
// finds, on random, crystalline (degenerate triangulation input) and strongly compressed beds; past the
// completeness bound it must fall back to the grid and say so; it rebuilds only after a skin/2 move.
#include <gtest/gtest.h>

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/topology/GridNeighbours.hpp"
#include "pkg/topology/NeighbourCollider.hpp"
#include "pkg/topology/SameCentres.hpp"

#include <cmath>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

using namespace compacta;

namespace {

constexpr double R = 1.0 / 4096.0;  // ~244 um, exact in binary so lattice coordinates are exact

using PairSet = std::set<std::pair<int, int>>;

PairSet toSet(const std::vector<CandidatePair>& pairs) {
    PairSet s;
    for (const auto& p : pairs) s.insert({p.i, p.j});
    return s;
}

// Pairs in `needed` missing from `have`, for a readable failure message.
std::vector<std::pair<int, int>> missing(const PairSet& needed, const PairSet& have) {
    std::vector<std::pair<int, int>> out;
    for (const auto& p : needed)
        if (!have.count(p)) out.push_back(p);
    return out;
}

// Random sequential addition in a cube of side `box`: centres at least minFactor (R_i + R_j) apart, so
// overlaps reach up to (1 - minFactor)(R_i + R_j). Radii uniform in [R(1 - poly), R(1 + poly)].
std::vector<Sphere> randomBed(int n, double box, double minFactor, double poly, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Sphere> s;
    s.reserve(n);
    // A cell grid keeps each attempt O(1).
    const double cell = 2.0 * R * (1.0 + poly);
    const int m = std::max(1, static_cast<int>(box / cell));
    std::vector<std::vector<int>> cells(static_cast<std::size_t>(m) * m * m);
    auto index = [&](double v) { return std::min(m - 1, std::max(0, static_cast<int>(v / box * m))); };
    long attempts = 0;
    while (static_cast<int>(s.size()) < n && ++attempts < 5000L * n) {
        const double r = R * (1.0 - poly + 2.0 * poly * u(rng));
        const Eigen::Vector3d p(box * u(rng), box * u(rng), box * u(rng));
        const int cx = index(p.x()), cy = index(p.y()), cz = index(p.z());
        bool ok = true;
        for (int dx = -1; dx <= 1 && ok; ++dx)
            for (int dy = -1; dy <= 1 && ok; ++dy)
                for (int dz = -1; dz <= 1 && ok; ++dz) {
                    const int x = cx + dx, y = cy + dy, z = cz + dz;
                    if (x < 0 || y < 0 || z < 0 || x >= m || y >= m || z >= m) continue;
                    for (int q : cells[(static_cast<std::size_t>(x) * m + y) * m + z]) {
                        const double dmin = minFactor * (r + s[q].radius);
                        if ((s[q].position - p).squaredNorm() < dmin * dmin) {
                            ok = false;
                            break;
                        }
                    }
                }
        if (!ok) continue;
        cells[(static_cast<std::size_t>(cx) * m + cy) * m + cz].push_back(static_cast<int>(s.size()));
        s.push_back({p, r});
    }
    EXPECT_EQ(static_cast<int>(s.size()), n) << "randomBed could not place every sphere: lower the density";
    return s;
}

std::vector<Sphere> simpleCubic(int nx, int ny, int nz, double spacing) {
    std::vector<Sphere> s;
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j)
            for (int k = 0; k < nz; ++k)
                s.push_back({Eigen::Vector3d(R + spacing * i, R + spacing * j, R + spacing * k), R});
    return s;
}

// FCC with nearest-neighbour distance `nn`: lattice constant a = sqrt(2) nn, four sites per cell.
std::vector<Sphere> faceCentredCubic(int cells, double nn) {
    const double a = std::sqrt(2.0) * nn;
    const Eigen::Vector3d basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    std::vector<Sphere> s;
    for (int i = 0; i < cells; ++i)
        for (int j = 0; j < cells; ++j)
            for (int k = 0; k < cells; ++k)
                for (const auto& b : basis) s.push_back({a * (Eigen::Vector3d(i, j, k) + b), R});
    return s;
}

double largestOverlapRatio(const std::vector<Sphere>& s) {
    double worst = 0.0;
    for (const auto& p : bruteForcePairs(s, 0.0))
        worst = std::max(worst, (s[p.i].radius + s[p.j].radius - (s[p.i].position - s[p.j].position).norm()) / R);
    return worst;
}

struct Built {
    Scene scene;
    std::shared_ptr<NeighbourCollider> collider;
};

NeighbourCollider::Params triangulation() {
    NeighbourCollider::Params p;
    p.search = NeighbourCollider::Search::Triangulation;
    return p;
}

Built build(std::vector<Sphere> spheres, NeighbourCollider::Params p = triangulation()) {
    Built b;
    b.scene.spheres = std::move(spheres);
    b.collider = std::make_shared<NeighbourCollider>(p);
    b.scene.engines = {b.collider};
    EXPECT_TRUE(b.collider->refresh(b.scene));
    return b;
}

// The core check: candidates hold every overlapping pair and every pair within the cutoff, and nothing
// else (the collider keeps edges shorter than R_i + R_j + skin), sorted, each once, i < j.
void expectComplete(const Built& b, const char* what) {
    const auto& s = b.scene.spheres;
    const PairSet have = toSet(b.scene.candidates);
    EXPECT_EQ(have.size(), b.scene.candidates.size()) << what << ": duplicate candidates";
    for (const auto& c : b.scene.candidates) EXPECT_LT(c.i, c.j) << what;
    const PairSet overlapping = toSet(bruteForcePairs(s, 0.0));
    const auto lost = missing(overlapping, have);
    EXPECT_TRUE(lost.empty()) << what << ": " << lost.size() << " of " << overlapping.size()
                              << " overlapping pairs are not candidates, e.g. (" << (lost.empty() ? -1 : lost[0].first)
                              << ", " << (lost.empty() ? -1 : lost[0].second) << ")";
    const PairSet withinCutoff = toSet(bruteForcePairs(s, b.collider->skin()));
    EXPECT_EQ(missing(withinCutoff, have).size(), 0u) << what << ": pairs within R_i + R_j + skin missing";
    EXPECT_EQ(missing(have, withinCutoff).size(), 0u) << what << ": candidates beyond the cutoff";
}

// The grid's pairs are brute force's pairs in the same (i, j) order.
void expectSamePairsInOrder(const std::vector<CandidatePair>& found, const std::vector<CandidatePair>& expected,
                            const std::string& what) {
    ASSERT_EQ(found.size(), expected.size()) << what;
    for (std::size_t k = 0; k < found.size(); ++k)
        EXPECT_TRUE(found[k].i == expected[k].i && found[k].j == expected[k].j) << what << ", " << k;
}
}  // namespace

TEST(Collider, RandomMonodisperseBedsAreComplete) {
    for (unsigned seed : {1u, 2u, 3u}) {
        // Touching-to-lightly-overlapping (up to 0.1 R) random beds, density ~0.45.
        Built b = build(randomBed(1200, 24.0 * R, 0.95, 0.0, seed));
        ASSERT_EQ(b.scene.spheres.size(), 1200u);
        EXPECT_FALSE(b.collider->stats().lastUsedGrid) << b.collider->stats().lastFallbackReason;
        EXPECT_GT(bruteForcePairs(b.scene.spheres, 0.0).size(), 100u);  // the check is not vacuous
        expectComplete(b, "random monodisperse");
    }
}

TEST(Collider, RandomPolydisperseBedIsComplete) {
    for (unsigned seed : {4u, 5u}) {
        Built b = build(randomBed(1000, 24.0 * R, 0.95, 0.2, seed));
        expectComplete(b, "random polydisperse");
        const auto& st = b.collider->stats();
        // Either the triangulation held every point, or the collider said why it used the grid.
        if (st.lastUsedGrid) {
            EXPECT_FALSE(st.lastFallbackReason.empty());
        } else {
            EXPECT_EQ(st.hiddenPoints, 0);
        }
    }
}

TEST(Collider, SimpleCubicCrystalDegenerateInput) {
    // Touching lattice: every cell's 8 centres are cospherical and every face coplanar.
    for (double spacing : {2.0 * R, 1.98 * R}) {
        Built b = build(simpleCubic(9, 9, 9, spacing));
        EXPECT_FALSE(b.collider->stats().lastUsedGrid) << b.collider->stats().lastFallbackReason;
        EXPECT_EQ(b.collider->stats().hiddenPoints, 0);
        expectComplete(b, "simple cubic");
        // Each interior site has 6 face neighbours within 2R + skin (diagonals at 2.83R are beyond).
        EXPECT_EQ(b.scene.candidates.size(), 3u * 9u * 9u * 8u);
    }
}

TEST(Collider, FaceCentredCubicCrystal) {
    for (double nn : {2.0 * R, 1.96 * R}) {
        Built b = build(faceCentredCubic(6, nn));
        EXPECT_FALSE(b.collider->stats().lastUsedGrid) << b.collider->stats().lastFallbackReason;
        expectComplete(b, "fcc");
        if (nn < 2.0 * R) {  // the 12 nearest neighbours overlap; the next shell (2.77 R) is beyond the skin
            EXPECT_EQ(bruteForcePairs(b.scene.spheres, 0.0).size(), b.scene.candidates.size());
        }
    }
}

TEST(Collider, CompressedBedBelowTheBoundKeepsTheTriangulation) {
    // Overlaps up to 0.4 R: past YADE's 0.27 R at rho = 0.75, still inside the provable bound at skin 0.1 R.
    Built b = build(randomBed(1200, 20.0 * R, 0.80, 0.0, 7), {0.1 * R, NeighbourCollider::Search::Triangulation, false});
    const double worst = largestOverlapRatio(b.scene.spheres);
    ASSERT_GT(worst, 0.3);
    ASSERT_LT(worst, b.collider->overlapBound());
    EXPECT_FALSE(b.collider->stats().lastUsedGrid) << b.collider->stats().lastFallbackReason;
    EXPECT_NEAR(b.collider->stats().maxOverlapRatio, worst, 1e-12);
    expectComplete(b, "compressed, below bound");
}

TEST(Collider, StronglyCompressedBedFallsBackToTheGridAndStaysComplete) {
    // Overlaps up to ~0.6 R, beyond the completeness bound (0.9 (0.586 - 0.707 skin/R) = 0.46 at skin 0.1 R).
    Built b = build(randomBed(1200, 18.0 * R, 0.70, 0.0, 8), {0.1 * R, NeighbourCollider::Search::Triangulation, false});
    const double worst = largestOverlapRatio(b.scene.spheres);
    ASSERT_GT(worst, b.collider->overlapBound());
    EXPECT_NEAR(b.collider->overlapBound(), 0.9 * (0.586 - 0.707 * 0.1), 1e-12);
    const auto& st = b.collider->stats();
    EXPECT_TRUE(st.lastUsedGrid);
    EXPECT_EQ(st.gridBuilds, 1);
    EXPECT_NE(st.lastFallbackReason.find("bound"), std::string::npos) << st.lastFallbackReason;
    EXPECT_NEAR(st.maxOverlapRatio, worst, 1e-12);
    expectComplete(b, "strongly compressed");
}

TEST(Collider, DuplicateCentresAreReportedAndStillComplete) {
    std::vector<Sphere> s = randomBed(300, 15.0 * R, 0.95, 0.0, 9);
    s[17].position = s[3].position;
    s[250].position = s[3].position;
    Built b = build(s);
    const auto& st = b.collider->stats();
    EXPECT_EQ(st.duplicatePoints, 2);
    EXPECT_TRUE(st.lastUsedGrid);
    EXPECT_FALSE(st.lastFallbackReason.empty());
    expectComplete(b, "duplicates");
    const PairSet have = toSet(b.scene.candidates);
    EXPECT_TRUE(have.count({3, 17}) && have.count({3, 250}) && have.count({17, 250}));
}

TEST(Collider, SameCentresPointToTheFirstOfTheirPoint) {
    // The shared rule of the collider's skipped repeats and the Laguerre cells' refusal: every coordinate equal
    // (0 and -0 alike), each repeat pointing at the first sphere of its point.
    std::vector<Sphere> s(6);
    s[0].position = {0.0, 1.0, 2.0};
    s[1].position = {-0.0, 1.0, 2.0};
    s[2].position = {0.0, 1.0, std::nextafter(2.0, 3.0)};
    s[3].position = {5.0, 5.0, 5.0};
    s[4].position = {0.0, 1.0, 2.0};
    s[5].position = {5.0, 5.0, 5.0};
    EXPECT_EQ(sameCentreAs(s), (std::vector<int>{-1, 0, -1, -1, 0, 3}));
    EXPECT_TRUE(sameCentreAs({}).empty());
}

TEST(Collider, RebuildsOnlyAfterHalfSkinDisplacement) {
    Built b = build(randomBed(800, 21.0 * R, 0.95, 0.0, 10));
    const double skin = b.collider->skin();
    EXPECT_NEAR(skin, 0.3 * R, 1e-15);  // default: 0.3 x mean radius
    const long builds = b.collider->stats().builds;
    const long sceneBuilds = b.scene.colliderBuilds;

    // Every particle moves by 0.49 skin in a random direction: no rebuild, and the old candidates still
    // hold every pair that overlaps now.
    std::vector<Eigen::Vector3d> atBuild;
    for (const Sphere& s : b.scene.spheres) atBuild.push_back(s.position);
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n01;
    for (Sphere& s : b.scene.spheres) {
        Eigen::Vector3d d(n01(rng), n01(rng), n01(rng));
        s.position += 0.49 * skin * d.normalized();
    }
    EXPECT_FALSE(b.collider->refresh(b.scene));
    EXPECT_EQ(b.collider->stats().builds, builds);
    EXPECT_EQ(b.scene.colliderBuilds, sceneBuilds);
    const auto lost = missing(toSet(bruteForcePairs(b.scene.spheres, 0.0)), toSet(b.scene.candidates));
    EXPECT_TRUE(lost.empty()) << lost.size() << " overlapping pairs lost without a rebuild";

    // One particle past skin/2 from where it was at the build triggers a rebuild.
    b.scene.spheres[6].position = atBuild[6] + Eigen::Vector3d(0.0, 0.0, 0.51 * skin);
    EXPECT_TRUE(b.collider->refresh(b.scene));
    EXPECT_EQ(b.collider->stats().builds, builds + 1);
    EXPECT_EQ(b.scene.colliderBuilds, sceneBuilds + 1);
    expectComplete(b, "after rebuild");
    // Nothing moved since: no rebuild.
    EXPECT_FALSE(b.collider->refresh(b.scene));
}

TEST(Collider, AnotherColliderRebuildForcesARebuild) {
    // Two colliders on one scene: each notices the lists were rebuilt by the other.
    Built b = build(randomBed(200, 13.0 * R, 0.95, 0.0, 12));
    NeighbourCollider other(NeighbourCollider::Params{});  // the grid search
    EXPECT_TRUE(other.refresh(b.scene));
    EXPECT_TRUE(b.collider->refresh(b.scene));
}

TEST(Collider, WallCandidatesAreComplete) {
    // A bed in a die of radius ~10R between punches at z = 0 and z = H, pressed into every wall.
    std::vector<Sphere> s = randomBed(600, 20.0 * R, 0.95, 0.0, 13);
    std::vector<Sphere> inDie;
    const double rD = 10.0 * R;
    for (Sphere p : s) {
        p.position.x() -= 10.0 * R;
        p.position.y() -= 10.0 * R;
        if (p.position.head<2>().norm() < rD - 0.8 * R) inDie.push_back(p);
    }
    Scene scene;
    scene.spheres = inDie;
    scene.walls.push_back({"lower_punch", Plane{Eigen::Vector3d(0, 0, 0.5 * R), Eigen::Vector3d::UnitZ()}});
    scene.walls.push_back({"upper_punch", Plane{Eigen::Vector3d(0, 0, 19.5 * R), -Eigen::Vector3d::UnitZ()}});
    scene.walls.push_back({"die", Cylinder{{0.0, 0.0}, rD - 0.3 * R}});
    NeighbourCollider collider({});
    collider.refresh(scene);
    const double skin = collider.skin();

    auto overlappingWallPairs = [&] {
        std::set<std::pair<int, int>> out;
        for (int w = 0; w < static_cast<int>(scene.walls.size()); ++w)
            for (int i = 0; i < static_cast<int>(scene.spheres.size()); ++i)
                if (scene.spheres[i].radius - wallGap(scene.walls[w], scene.spheres[i].position).gap > 0.0)
                    out.insert({i, w});
        return out;
    };
    auto candidates = [&] {
        std::set<std::pair<int, int>> out;
        for (const auto& c : scene.wallCandidates) out.insert({c.particle, c.wall});
        return out;
    };
    std::set<std::pair<int, int>> touching = overlappingWallPairs();
    std::set<int> wallsTouched;
    for (const auto& p : touching) wallsTouched.insert(p.second);
    ASSERT_EQ(wallsTouched.size(), 3u);  // every wall has contacts, so the check is not vacuous
    EXPECT_TRUE(missing(touching, candidates()).empty());

    // Particles move by < skin/2 and the upper punch by < skin/2: no refresh, still complete.
    const long wallBuilds = collider.stats().wallBuilds;
    std::mt19937_64 rng(14);
    std::normal_distribution<double> n01;
    for (Sphere& p : scene.spheres) p.position += 0.45 * skin * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
    std::get<Plane>(scene.walls[1].shape).point.z() -= 0.45 * skin;
    EXPECT_FALSE(collider.refresh(scene));
    EXPECT_EQ(collider.stats().wallBuilds, wallBuilds);
    EXPECT_TRUE(missing(overlappingWallPairs(), candidates()).empty()) << "wall contacts lost without a refresh";

    // The punch goes on past skin/2 since the last wall refresh: the wall lists refresh, pairs do not.
    const long builds = collider.stats().builds;
    std::get<Plane>(scene.walls[1].shape).point.z() -= 0.1 * skin;
    EXPECT_TRUE(collider.refresh(scene));
    EXPECT_EQ(collider.stats().wallBuilds, wallBuilds + 1);
    EXPECT_EQ(collider.stats().builds, builds);
    EXPECT_TRUE(missing(overlappingWallPairs(), candidates()).empty());
}

TEST(Collider, NoWallsNoWallCandidates) {
    Built b = build(randomBed(200, 13.0 * R, 0.9, 0.0, 15));
    EXPECT_TRUE(b.scene.wallCandidates.empty());
    EXPECT_FALSE(b.scene.candidates.empty());
}

TEST(Collider, TinyScenesAndBruteForceCheckMode) {
    Built empty = build({});
    EXPECT_TRUE(empty.scene.candidates.empty());
    Built one = build({{Eigen::Vector3d::Zero(), R}});
    EXPECT_TRUE(one.scene.candidates.empty());
    Built two = build({{Eigen::Vector3d::Zero(), R}, {Eigen::Vector3d(1.9 * R, 0, 0), R}});
    ASSERT_EQ(two.scene.candidates.size(), 1u);
    // checkBruteForce compares every rebuild with O(N^2): it must agree on a real bed.
    NeighbourCollider::Params p = triangulation();
    p.checkBruteForce = true;
    EXPECT_NO_THROW(build(randomBed(500, 17.0 * R, 0.9, 0.1, 16), p));
    // The grid search (the default) gives the same complete set.
    Built grid = build(randomBed(500, 17.0 * R, 0.9, 0.0, 17), NeighbourCollider::Params{});
    EXPECT_TRUE(grid.collider->stats().lastUsedGrid);
    expectComplete(grid, "grid search");
    // The declaration names the searches in order; a value past them is no search.
    NeighbourCollider::Params unknown;
    unknown.search = static_cast<NeighbourCollider::Search>(2);
    EXPECT_THROW(NeighbourCollider(unknown, ""), InputError);
}

TEST(Collider, BadInputThrows) {
    EXPECT_THROW(NeighbourCollider({-1e-6}), InputError);
    EXPECT_THROW(NeighbourCollider({std::nan("")}), InputError);
    Scene scene;
    scene.spheres = {{Eigen::Vector3d::Zero(), R}, {Eigen::Vector3d(NAN, 0, 0), R}};
    NeighbourCollider c({});
    EXPECT_THROW(c.refresh(scene), InputError);
    scene.spheres = {{Eigen::Vector3d::Zero(), R}, {Eigen::Vector3d(R, 0, 0), 0.0}};
    EXPECT_THROW(c.refresh(scene), InputError);
}

TEST(Collider, GridSearchEqualsBruteForceInOrderOnDenseAndSparseBoxes) {
    // The dense cell array (a compact bed, equal and unequal radii) and the hashed cells it falls back to
    // when one particle sits far away (too many empty cells): both give brute force's pairs, ordered by (i, j).
    const double skin = 0.3 * R;
    for (double poly : {0.0, 0.3}) {
        const std::vector<Sphere> bed = randomBed(350, 12.0 * R, 0.80, poly, 12);
        const std::vector<CandidatePair> dense = gridPairs(bed, skin);
        const std::vector<CandidatePair> expected = bruteForcePairs(bed, skin);
        ASSERT_GT(expected.size(), 900u);  // not vacuous
        expectSamePairsInOrder(dense, expected, "dense, poly " + std::to_string(poly));
    }
    std::vector<Sphere> s = randomBed(350, 12.0 * R, 0.80, 0.0, 12);
    s.push_back({Eigen::Vector3d(1e4 * R, -3e3 * R, 7e3 * R), R});
    const std::vector<CandidatePair> hashed = gridPairs(s, skin);
    expectSamePairsInOrder(hashed, bruteForcePairs(s, skin), "hashed");
}
