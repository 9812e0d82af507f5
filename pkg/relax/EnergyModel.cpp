#include "pkg/relax/EnergyModel.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/relax/Threads.hpp"
#include "pkg/relax/VectorPow.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <unordered_set>

namespace compacta {

namespace {
// One UnloadingLaw per candidate from its committed gamma_max (gammaMaxOf(k)); `withHistory` lists the
// candidates that have one. Pairs and walls alike.
template <class GammaMaxOf>
void bindUnloadingLaws(const std::vector<PowerLaw>& laws, double modulus, GammaMaxOf gammaMaxOf,
                       std::vector<UnloadingLaw>& out, std::vector<int>& withHistory) {
    out.resize(laws.size());
    withHistory.clear();
    for (std::size_t k = 0; k < laws.size(); ++k) {
        const double gammaMax = gammaMaxOf(k);
        out[k] = UnloadingLaw(laws[k], modulus, gammaMax);
        if (gammaMax > 0.0) withHistory.push_back(static_cast<int>(k));
    }
}

using Block = Eigen::Matrix3d;

// Adds the 3x3 block b to a lower-triangular CSC matrix, given the value index where each of the block's
// columns starts (its rows are contiguous in each column). A diagonal block stores rows k..2 of column k.
inline void addBlock(double* values, const int* columnStart, const Block& b, bool diagonalBlock) {
    for (int k = 0; k < 3; ++k) {
        const int first = diagonalBlock ? k : 0;
        for (int r = first; r < 3; ++r) values[columnStart[k] + r - first] += b(r, k);
    }
}

// Calls body(std::true_type) in a periodic cell, body(std::false_type) otherwise: each loop over the pairs is
// compiled twice, and a die scene runs the loop it always ran, without image translations.
template <class Body>
inline decltype(auto) withCellKind(const Scene& scene, Body&& body) {
    if (scene.cell) return body(std::true_type{});
    return body(std::false_type{});
}

// x_j - x_i of candidate k; in a periodic cell, through the image the collider chose.
template <bool Periodic>
inline Eigen::Vector3d separation(const Scene& scene, std::size_t k) {
    const auto& c = scene.candidates[k];
    const Eigen::Vector3d d = scene.spheres[c.j].position - scene.spheres[c.i].position;
    if constexpr (Periodic) return d + scene.cell->translation(scene.candidateImages[k]);
    return d;
}

struct PairGeometry {
    Eigen::Vector3d normal;  // from i to j
    double distance;
    double overlap;
};

// Calls touching(k, candidate, geometry) for every candidate pair k that overlaps (pairs apart are rejected
// on the squared distance, before any square root). evaluate() has its own vectorized loop.
template <bool Periodic, class Touching>
inline void forEachPairContactIn(const Scene& scene, Touching& touching) {
    const auto& s = scene.spheres;
    for (std::size_t k = 0; k < scene.candidates.size(); ++k) {
        const auto& c = scene.candidates[k];
        const Eigen::Vector3d d = separation<Periodic>(scene, k);
        const double reach = s[c.i].radius + s[c.j].radius;
        const double dist2 = d.squaredNorm();
        if (!(dist2 < reach * reach)) continue;
        const double dist = std::sqrt(dist2);
        const Eigen::Vector3d normal = dist > 0.0 ? Eigen::Vector3d(d * (1.0 / dist)) : Eigen::Vector3d::UnitZ();
        touching(k, c, PairGeometry{normal, dist, reach - dist});
    }
}

template <class Touching>
inline void forEachPairContact(const Scene& scene, Touching&& touching) {
    withCellKind(scene, [&](auto periodic) { forEachPairContactIn<decltype(periodic)::value>(scene, touching); });
}

// The passes of evaluate() after the gather, each branch-free over plain arrays so the compiler vectorizes
// the square roots and the division (this file is built with -fno-math-errno for that).
// Geometry of each touching pair, from its centre distance^2 dist2 and R_i + R_j = reach: the overlap, 1/d
// (in scale, until the force multiplies it: the gradient term is (F/d)(x_j - x_i)) and gamma/(R_i + R_j).
// One sqrt and one division, for both 1/d and 1/(R_i + R_j). Coincident centres (dist2 = 0) give non-finite
// values the caller replaces.
void touchingPairGeometry(std::size_t count, const double* __restrict dist2, const double* __restrict reach,
                          double* __restrict gamma, double* __restrict scale, double* __restrict relative) {
    for (std::size_t t = 0; t < count; ++t) {
        const double dist = std::sqrt(dist2[t]);
        const double q = 1.0 / (dist * reach[t]);
        gamma[t] = reach[t] - dist;
        scale[t] = q * reach[t];
        relative[t] = gamma[t] * q * dist;
    }
}

// One law F = C gamma^p, W = F gamma/(p + 1) for every pair: gamma^p as gamma sqrt(gamma) for p = 3/2, else by
// the vector pow; then force, energy, and F/d in scale.
void uniformLawForces(std::size_t count, const PowerLaw& law, const double* __restrict gamma,
                      double* __restrict power, double* __restrict force, double* __restrict energy,
                      double* __restrict scale) {
    if (law.exponent == 1.5) {
        for (std::size_t t = 0; t < count; ++t) power[t] = gamma[t] * std::sqrt(gamma[t]);
    } else {
        vectorPow(count, gamma, law.exponent, power);
    }
    const double c = law.coefficient, e = law.energyFactor;
    for (std::size_t t = 0; t < count; ++t) {
        force[t] = c * power[t];
        energy[t] = force[t] * gamma[t] * e;
        scale[t] *= force[t];
    }
}

// Calls touching(k, particle, gap, delta) for every wall candidate k whose particle penetrates the wall by
// delta > 0.
template <class Touching>
inline void forEachWallContact(const Scene& scene, Touching&& touching) {
    const auto& s = scene.spheres;
    for (std::size_t k = 0; k < scene.wallCandidates.size(); ++k) {
        const auto& c = scene.wallCandidates[k];
        const WallGap g = wallGap(scene.walls[c.wall], s[c.particle].position);
        const double delta = s[c.particle].radius - g.gap;
        if (delta > 0.0) touching(k, c.particle, g, delta);
    }
}
}  // namespace

bool EnergyModel::isBoundTo(const Scene& scene) const {
    return boundBuild_ == scene.colliderBuilds && boundParticles_ == scene.spheres.size() &&
           (!history_ || boundHistory_ == scene.contactHistory.version());
}

namespace {
// The model with unit stiffness (kappa = 1 Pa or E = 1 Pa: the law's stiffness scale, ContactLaws.hpp), and the
// stiffness it took out: forces are linear in the stiffness (SPEC 1), so the laws of the copy are the user's
// divided by it, computed without it.
ContactModel unitStiffness(const ContactModel& model, double& stiffness) {
    ContactModel unit = model;
    stiffness = stiffnessOf(model.law);
    unit.law = scaledLaw(model.law, stiffness);
    return unit;
}
}  // namespace

void EnergyModel::bind(const Scene& scene, const ContactModel& userModel) {
    const auto& s = scene.spheres;
    // The solver's force unit: the stiffness times the unit-stiffness force of two mean spheres at overlap 2R,
    // the second rounded to an even power of two. The laws the solvers see are then the same numbers for every
    // kappa (or E), so their paths do not depend on it at all; and forces are of order one.
    double stiffness = 1.0;
    const ContactModel model = unitStiffness(userModel, stiffness);
    double radiusSum = 0.0;
    for (const Sphere& sp : s) radiusSum += sp.radius;
    double scale = 1.0;
    if (!s.empty() && radiusSum > 0.0) {
        const double r = radiusSum / s.size();
        const double reference = model.pair(r, r).force(2.0 * r);
        // An even power of two, so that sqrt(stiffness) (FIRE's time step) scales exactly too.
        if (std::isfinite(reference) && reference > 0.0)
            scale = std::exp2(2.0 * std::round(0.5 * std::log2(reference)));
    }
    forceUnit_ = stiffness * scale;
    bool uniform = true;
    for (const Sphere& sp : s) uniform = uniform && sp.radius == s.front().radius;
    pairLaws_.resize(scene.candidates.size());
    if (uniform && !s.empty()) {
        std::fill(pairLaws_.begin(), pairLaws_.end(), model.pair(s.front().radius, s.front().radius));
    } else {
        for (std::size_t k = 0; k < scene.candidates.size(); ++k)
            pairLaws_[k] = model.pair(s[scene.candidates[k].i].radius, s[scene.candidates[k].j].radius);
    }
    if (scene.cell && scene.candidateImages.size() != scene.candidates.size())
        throw CompactaError("EnergyModel: a periodic scene's candidates have no images (its collider is not periodic)");
    wallLaws_.resize(scene.wallCandidates.size());
    for (std::size_t k = 0; k < scene.wallCandidates.size(); ++k) {
        const auto& c = scene.wallCandidates[k];
        wallLaws_[k] = model.wall(s[c.particle].radius, scene.walls[c.wall]);
    }
    const double toUnit = 1.0 / scale;  // a power of two: exact
    for (PowerLaw& law : pairLaws_) law.coefficient *= toUnit;
    for (PowerLaw& law : wallLaws_) law.coefficient *= toUnit;
    uniformLaw_ = uniform && !pairLaws_.empty();
    // A rebind for a new history keeps the candidates, and so the Hessian pattern (and its factorization).
    if (boundBuild_ != scene.colliderBuilds || boundParticles_ != s.size()) patternStale_ = true;
    boundBuild_ = scene.colliderBuilds;
    boundParticles_ = s.size();
    history_ = model.hasHistory();
    if (history_) bindHistory(scene, model, toUnit);
}

void EnergyModel::bindHistory(const Scene& scene, const ContactModel& unitModel, double toUnit) {
    const ContactHistory& history = scene.contactHistory;
    const double modulus = unitModel.contactModulus() * toUnit;  // E* in the force unit of the laws
    bindUnloadingLaws(pairLaws_, modulus, [&](std::size_t k) {
        return history.pair(scene.candidates[k].i, scene.candidates[k].j);
    }, pairHistory_, historyPairs_);
    pairMaxOverlap_.resize(pairHistory_.size());
    for (std::size_t k = 0; k < pairHistory_.size(); ++k) pairMaxOverlap_[k] = pairHistory_[k].maxOverlap();
    bindUnloadingLaws(wallLaws_, modulus, [&](std::size_t k) {
        return history.wall(scene.wallCandidates[k].particle, scene.wallCandidates[k].wall);
    }, wallHistory_, historyWalls_);
    // A contact that separated beyond the candidates' reach keeps its dissipated work too, so a rebuild that
    // drops it leaves the energy unchanged. (Usually every history entry is a candidate: nothing to add.)
    detachedEnergy_ = 0.0;
    if (historyPairs_.size() < history.pairs().size()) addDetachedPairs(scene, unitModel, modulus, toUnit);
    if (historyWalls_.size() < history.walls().size()) addDetachedWalls(scene, unitModel, modulus, toUnit);
    boundHistory_ = history.version();
}

void EnergyModel::addDetachedPairs(const Scene& scene, const ContactModel& unitModel, double modulus,
                                   double toUnit) {
    const auto& s = scene.spheres;
    std::unordered_set<ContactHistory::Key> listed;
    for (int k : historyPairs_) listed.insert(ContactHistory::pairKey(scene.candidates[k].i, scene.candidates[k].j));
    for (const auto& [key, gammaMax] : scene.contactHistory.pairs()) {
        if (listed.count(key)) continue;
        int i, j;
        ContactHistory::bodiesOf(key, i, j);
        if (i >= static_cast<int>(s.size()) || j >= static_cast<int>(s.size())) continue;
        PowerLaw law = unitModel.pair(s[i].radius, s[j].radius);
        law.coefficient *= toUnit;
        detachedEnergy_ += UnloadingLaw(law, modulus, gammaMax).energyFloor();
    }
}

void EnergyModel::addDetachedWalls(const Scene& scene, const ContactModel& unitModel, double modulus,
                                   double toUnit) {
    const auto& s = scene.spheres;
    std::unordered_set<ContactHistory::Key> listed;
    for (int k : historyWalls_)
        listed.insert(ContactHistory::wallKey(scene.wallCandidates[k].particle, scene.wallCandidates[k].wall));
    for (const auto& [key, gammaMax] : scene.contactHistory.walls()) {
        if (listed.count(key)) continue;
        int particle, wall;
        ContactHistory::bodiesOf(key, particle, wall);
        if (particle >= static_cast<int>(s.size()) || wall >= static_cast<int>(scene.walls.size())) continue;
        PowerLaw law = unitModel.wall(s[particle].radius, scene.walls[wall]);
        law.coefficient *= toUnit;
        detachedEnergy_ += 0.5 * UnloadingLaw(law, modulus, gammaMax).energyFloor();
    }
}

template <class Body>
decltype(auto) EnergyModel::withLaws(Body&& body) const {
    if (history_)
        return body([this](std::size_t k) -> const UnloadingLaw& { return pairHistory_[k]; },
                    [this](std::size_t k) -> const UnloadingLaw& { return wallHistory_[k]; });
    return body([this](std::size_t k) -> const PowerLaw& { return pairLaws_[k]; },
                [this](std::size_t k) -> const PowerLaw& { return wallLaws_[k]; });
}

void EnergyModel::buildPattern(const Scene& scene) {
    // Every particle's diagonal block plus the block of every candidate pair, present whether or not the
    // pair touches, so one symbolic factorization lasts until the next collider rebuild. Lower triangle only.
    const int n = static_cast<int>(scene.spheres.size());
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(6 * n + 9 * scene.candidates.size());
    for (int p = 0; p < n; ++p)
        for (int c = 0; c < 3; ++c)
            for (int r = c; r < 3; ++r) entries.emplace_back(3 * p + r, 3 * p + c, 0.0);
    for (const auto& c : scene.candidates)
        for (int col = 0; col < 3; ++col)
            for (int row = 0; row < 3; ++row) entries.emplace_back(3 * c.j + row, 3 * c.i + col, 0.0);
    hessian_.resize(3 * n, 3 * n);
    hessian_.setFromTriplets(entries.begin(), entries.end());
    hessian_.makeCompressed();

    diagonal_.resize(3 * n);
    for (int d = 0; d < 3 * n; ++d) diagonal_[d] = entryIndex(d, d);
    pairOffset_.resize(3 * scene.candidates.size());
    for (std::size_t k = 0; k < scene.candidates.size(); ++k) {
        const auto& c = scene.candidates[k];
        for (int col = 0; col < 3; ++col) pairOffset_[3 * k + col] = entryIndex(3 * c.j, 3 * c.i + col);
    }
    ++patternVersion_;
    patternStale_ = false;
}

int EnergyModel::entryIndex(int row, int col) const {
    const int* outer = hessian_.outerIndexPtr();
    const int* inner = hessian_.innerIndexPtr();
    const int* found = std::lower_bound(inner + outer[col], inner + outer[col + 1], row);
    return static_cast<int>(found - inner);
}

EnergyModel::Evaluation EnergyModel::evaluate(const Scene& scene, Eigen::VectorXd& gradient) const {
    return withCellKind(scene, [&](auto periodic) {
        constexpr bool P = decltype(periodic)::value;
        if (history_) return evaluateIn<P, true>(scene, gradient);
        return threads() > 1 ? evaluateThreaded<P>(scene, gradient) : evaluateIn<P, false>(scene, gradient);
    });
}

template <bool Periodic, bool History>
EnergyModel::Evaluation EnergyModel::evaluateIn(const Scene& scene, Eigen::VectorXd& gradient) const {
    const auto& s = scene.spheres;
    const int n = static_cast<int>(s.size());
    gradient.setZero(3 * n);
    Evaluation ev;
    double forceSum = 0.0;
    const std::size_t touching = gatherTouchingPairs<Periodic>(scene);
    pairForces(0, touching);
    std::size_t touchingPairsWithHistory = 0, touchingWallsWithHistory = 0;
    if constexpr (History) touchingPairsWithHistory = unloadingForces(touching);
    // Scatter and statistics; the centre difference is read again rather than stored (fewer streams).
    for (std::size_t t = 0; t < touching; ++t) {
        const auto& c = scene.candidates[scratch_.pair[t]];
        Eigen::Vector3d d = separation<Periodic>(scene, scratch_.pair[t]);
        double relative = scratch_.relative[t];
        double scale = scratch_.scale[t];
        if (!(scratch_.distance2[t] > 0.0)) {  // coincident centres: push apart along z
            d = Eigen::Vector3d::UnitZ();
            relative = 1.0;
            scale = scratch_.force[t];
        }
        ev.energy += scratch_.energy[t];
        gradient.segment<3>(3 * c.i) += scale * d;
        gradient.segment<3>(3 * c.j) -= scale * d;
        ev.maxRelativeOverlap = std::max(ev.maxRelativeOverlap, relative);
        double loaded = relative;  // gamma/(R_i + R_j) that carries force
        if constexpr (History) {
            const int k = scratch_.pair[t];
            if (scratch_.overlap[t] < pairMaxOverlap_[k])  // unloaded: only gamma - gamma_r carries force
                loaded = std::max(0.0, scratch_.overlap[t] - pairHistory_[k].residualOverlap()) / scratch_.reach[t];
            ev.maxLoadedOverlap = std::max(ev.maxLoadedOverlap, loaded);
        }
        if (loaded > forceThreshold_) {
            forceSum += scratch_.force[t];
            ++ev.forceContacts;
        }
    }
    touchingWallsWithHistory = addWallContacts<History>(scene, gradient, ev, forceSum);
    if constexpr (History) {
        // Only when some contact with history does not touch does the dissipated work need a pass of its own.
        ev.energy += separatedEnergy<Periodic>(scene, touchingPairsWithHistory < historyPairs_.size(),
                                               touchingWallsWithHistory < historyWalls_.size());
    } else {
        ev.maxLoadedOverlap = ev.maxRelativeOverlap;  // every overlap carries force
    }
    finishEvaluation(scene, gradient, forceSum, ev);
    return ev;
}

template <bool History>
std::size_t EnergyModel::addWallContacts(const Scene& scene, Eigen::VectorXd& gradient, Evaluation& ev,
                                         double& forceSum) const {
    const auto& s = scene.spheres;
    std::size_t touchingWallsWithHistory = 0;
    ev.maxOverlapRatio = 2.0 * ev.maxRelativeOverlap;  // gamma/R of the pairs; the walls' gamma_w/R next
    withLaws([&](auto, auto wallLaw) {
        forEachWallContact(scene, [&](std::size_t k, int particle, const WallGap& g, double delta) {
            double f, w;
            wallLaw(k).forceAndEnergy(2.0 * delta, f, w);
            ev.energy += 0.5 * w;
            gradient.segment<3>(3 * particle) -= f * g.normal;
            const double relative = delta / s[particle].radius;
            ev.maxRelativeOverlap = std::max(ev.maxRelativeOverlap, relative);
            ev.maxOverlapRatio = std::max(ev.maxOverlapRatio, 2.0 * relative);  // gamma_w = 2 delta
            double loaded = relative;
            if constexpr (History) {
                const UnloadingLaw& law = wallHistory_[k];
                touchingWallsWithHistory += law.hasHistory();
                if (law.unloads(2.0 * delta))
                    loaded = std::max(0.0, delta - 0.5 * law.residualOverlap()) / s[particle].radius;
                ev.maxLoadedOverlap = std::max(ev.maxLoadedOverlap, loaded);
            }
            if (loaded > forceThreshold_) {
                forceSum += f;
                ++ev.forceContacts;
            }
        });
    });
    return touchingWallsWithHistory;
}

template <bool Periodic>
EnergyModel::Evaluation EnergyModel::evaluateThreaded(const Scene& scene, Eigen::VectorXd& gradient) const {
    const int n = static_cast<int>(scene.spheres.size());
    gradient.resize(3 * n);
    Evaluation ev;
    double forceSum = 0.0;
    const std::size_t touching = gatherTouchingPairsThreaded<Periodic>(scene);
    pairForcesThreaded(touching);
    PairScratch& p = scratch_;
    p.terms.resize(3 * touching);
    const long count = static_cast<long>(touching);
#pragma omp parallel for schedule(static, 1024)
    for (long t = 0; t < count; ++t) {  // the gradient term of each pair, as the serial scatter forms it
        Eigen::Vector3d d = separation<Periodic>(scene, p.pair[t]);
        double scale = p.scale[t];
        if (!(p.distance2[t] > 0.0)) {  // coincident centres: push apart along z
            d = Eigen::Vector3d::UnitZ();
            p.relative[t] = 1.0;
            scale = p.force[t];
        }
        Eigen::Map<Eigen::Vector3d>(&p.terms[3 * t]) = scale * d;
    }
    if (particlePairsBuild_ != boundBuild_) {  // bind() follows every rebuild (refreshCandidates)
        particlePairs_.build(scene.candidates, n);
        particlePairsBuild_ = boundBuild_;
    }
    particlePairs_.accumulate(p.touchIndex, p.terms, gradient);
    for (std::size_t t = 0; t < touching; ++t) {  // the serial sums, in pair order
        ev.energy += p.energy[t];
        ev.maxRelativeOverlap = std::max(ev.maxRelativeOverlap, p.relative[t]);
        if (p.relative[t] > forceThreshold_) {
            forceSum += p.force[t];
            ++ev.forceContacts;
        }
    }
    addWallContacts<false>(scene, gradient, ev, forceSum);
    ev.maxLoadedOverlap = ev.maxRelativeOverlap;
    finishEvaluation(scene, gradient, forceSum, ev);
    return ev;
}

void EnergyModel::finishEvaluation(const Scene& scene, const Eigen::VectorXd& gradient, double forceSum,
                                   Evaluation& ev) const {
    ev.meanForce = ev.forceContacts > 0 ? forceSum / ev.forceContacts : 0.0;
    ev.unjammed = ev.maxLoadedOverlap <= std::max(forceThreshold_, scene.contactResolution);
    const long n = gradient.size() / 3;
    double worst2 = 0.0;
#pragma omp parallel for reduction(max : worst2) schedule(static, 1024) if (threads() > 1)
    for (long p = 0; p < n; ++p) worst2 = std::max(worst2, gradient.segment<3>(3 * p).squaredNorm());
    ev.maxResidual = std::sqrt(worst2);
    ev.finite = std::isfinite(ev.energy) && std::isfinite(ev.maxResidual);
}

template <bool Periodic>
std::size_t EnergyModel::gatherTouchingPairsThreaded(const Scene& scene) const {
    // Two passes over fixed blocks of candidates: count and mark the touching ones, then, from each block's
    // first index (a prefix sum), write them in candidate order, as the serial gather does.
    constexpr long kBlock = 4096;
    const auto& s = scene.spheres;
    const long candidates = static_cast<long>(scene.candidates.size());
    const long blocks = (candidates + kBlock - 1) / kBlock;
    PairScratch& p = scratch_;
    p.resize(candidates);
    p.touchIndex.resize(candidates);
    p.candidateDistance2.resize(candidates);
    p.blockStart.assign(blocks + 1, 0);
#pragma omp parallel for schedule(static)
    for (long b = 0; b < blocks; ++b) {
        int local = 0;
        for (long k = b * kBlock; k < std::min(candidates, (b + 1) * kBlock); ++k) {
            const auto& c = scene.candidates[k];
            const double reach = s[c.i].radius + s[c.j].radius;
            const double dist2 = separation<Periodic>(scene, k).squaredNorm();
            p.candidateDistance2[k] = dist2;
            p.touchIndex[k] = dist2 < reach * reach ? local++ : -1;
        }
        p.blockStart[b + 1] = local;
    }
    for (long b = 0; b < blocks; ++b) p.blockStart[b + 1] += p.blockStart[b];
#pragma omp parallel for schedule(static)
    for (long b = 0; b < blocks; ++b) {
        for (long k = b * kBlock; k < std::min(candidates, (b + 1) * kBlock); ++k) {
            if (p.touchIndex[k] < 0) continue;
            const int t = p.blockStart[b] + p.touchIndex[k];
            const auto& c = scene.candidates[k];
            p.touchIndex[k] = t;
            p.pair[t] = static_cast<int>(k);
            p.distance2[t] = p.candidateDistance2[k];
            p.reach[t] = s[c.i].radius + s[c.j].radius;
        }
    }
    return static_cast<std::size_t>(p.blockStart[blocks]);
}

void EnergyModel::pairForcesThreaded(std::size_t touching) const {
    // The serial passes over blocks whose length is a multiple of any vector width: every pair goes through
    // the same (vector or scalar) arithmetic as in one pass over all of them.
    constexpr long kBlock = 4096;
    const long count = static_cast<long>(touching), blocks = (count + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
    for (long b = 0; b < blocks; ++b) {
        const std::size_t first = static_cast<std::size_t>(b * kBlock);
        const std::size_t length = static_cast<std::size_t>(std::min(count, (b + 1) * kBlock) - b * kBlock);
        pairForces(first, length);
    }
}

template <bool Periodic>
std::size_t EnergyModel::gatherTouchingPairs(const Scene& scene) const {
    const auto& s = scene.spheres;
    const std::size_t candidates = scene.candidates.size();
    scratch_.resize(candidates);
    std::size_t t = 0;
    for (std::size_t k = 0; k < candidates; ++k) {
        const auto& c = scene.candidates[k];
        const double reach = s[c.i].radius + s[c.j].radius;
        const double dist2 = separation<Periodic>(scene, k).squaredNorm();
        if (dist2 < reach * reach) {
            scratch_.pair[t] = static_cast<int>(k);
            scratch_.distance2[t] = dist2;
            scratch_.reach[t] = reach;
            ++t;
        }
    }
    return t;
}

void EnergyModel::pairForces(std::size_t first, std::size_t length) const {
    PairScratch& p = scratch_;
    touchingPairGeometry(length, p.distance2.data() + first, p.reach.data() + first, p.overlap.data() + first,
                         p.scale.data() + first, p.relative.data() + first);
    if (uniformLaw_) {
        uniformLawForces(length, pairLaws_.front(), p.overlap.data() + first, p.power.data() + first,
                         p.force.data() + first, p.energy.data() + first, p.scale.data() + first);
        return;
    }
    for (std::size_t t = first; t < first + length; ++t) {  // unequal radii: a law per pair, scalar
        double f, w;
        pairLaws_[p.pair[t]].forceAndEnergy(p.overlap[t], f, w);
        p.force[t] = f;
        p.energy[t] = w;
        p.scale[t] *= f;
    }
}

std::size_t EnergyModel::unloadingForces(std::size_t touching) const {
    PairScratch& p = scratch_;
    std::size_t withHistory = 0;
    for (std::size_t t = 0; t < touching; ++t) {
        const double gammaMax = pairMaxOverlap_[p.pair[t]];
        withHistory += gammaMax > 0.0;
        if (!(p.overlap[t] < gammaMax)) continue;  // loading: the plastic values stand
        double f, w;
        pairHistory_[p.pair[t]].forceAndEnergy(p.overlap[t], f, w);
        p.force[t] = f;
        p.energy[t] = w;
        p.scale[t] = f / std::sqrt(p.distance2[t]);  // F/d
    }
    return withHistory;
}

template <bool Periodic>
double EnergyModel::separatedEnergy(const Scene& scene, bool pairsApart, bool wallsApart) const {
    const auto& s = scene.spheres;
    double e = detachedEnergy_;
    if (pairsApart)
        for (int k : historyPairs_) {
            const auto& c = scene.candidates[k];
            const double reach = s[c.i].radius + s[c.j].radius;
            if (!(separation<Periodic>(scene, k).squaredNorm() < reach * reach)) e += pairHistory_[k].energyFloor();
        }
    if (wallsApart)
        for (int k : historyWalls_) {
            const auto& c = scene.wallCandidates[k];
            if (!(s[c.particle].radius - wallGap(scene.walls[c.wall], s[c.particle].position).gap > 0.0))
                e += 0.5 * wallHistory_[k].energyFloor();
        }
    return e;
}

void EnergyModel::PairScratch::resize(std::size_t candidates) {
    if (pair.size() >= candidates) return;
    for (auto* v : {&distance2, &reach, &overlap, &power, &scale, &force, &energy, &relative}) v->resize(candidates);
    pair.resize(candidates);
}

double EnergyModel::energy(const Scene& scene) const {
    const auto& s = scene.spheres;
    double e = 0.0;
    withLaws([&](auto pairLaw, auto wallLaw) {
        withCellKind(scene, [&](auto periodic) {
            for (std::size_t k = 0; k < scene.candidates.size(); ++k) {
                const auto& c = scene.candidates[k];
                const double overlap =
                    s[c.i].radius + s[c.j].radius - separation<decltype(periodic)::value>(scene, k).norm();
                if (overlap > 0.0) e += pairLaw(k).energy(overlap);
            }
            if (history_) e += separatedEnergy<decltype(periodic)::value>(scene, true, true);
        });
        forEachWallContact(scene, [&](std::size_t k, int, const WallGap&, double delta) {
            e += 0.5 * wallLaw(k).energy(2.0 * delta);
        });
    });
    return e;
}

double EnergyModel::particleStiffness(const Scene& scene, std::vector<double>& k) const {
    k.assign(scene.spheres.size(), 0.0);
    withLaws([&](auto pairLaw, auto wallLaw) {
        forEachPairContact(scene, [&](std::size_t c, const CandidatePair& pair, const PairGeometry& g) {
            const double stiffness = pairLaw(c).stiffness(g.overlap);
            k[pair.i] += stiffness;
            k[pair.j] += stiffness;
        });
        forEachWallContact(scene, [&](std::size_t c, int particle, const WallGap& g, double delta) {
            double f, stiffness;
            wallLaw(c).forceAndStiffness(2.0 * delta, f, stiffness);
            k[particle] += 2.0 * stiffness + (g.curvature > 0.0 ? f * g.curvature : 0.0);  // trace(T - n n^T) = 1
        });
    });
    return k.empty() ? 0.0 : *std::max_element(k.begin(), k.end());
}

void EnergyModel::assembleHessian(const Scene& scene, bool psdOnly) {
    if (patternStale_) buildPattern(scene);
    double* values = hessian_.valuePtr();
    std::fill(values, values + hessian_.nonZeros(), 0.0);
    int diag[3];
    auto diagonalOf = [&](int p) {
        for (int k = 0; k < 3; ++k) diag[k] = diagonal_[3 * p + k];
        return diag;
    };
    withLaws([&](auto pairLaw, auto wallLaw) {
        forEachPairContact(scene, [&](std::size_t k, const CandidatePair& c, const PairGeometry& g) {
            double f, stiffness;
            pairLaw(k).forceAndStiffness(g.overlap, f, stiffness);
            const Block nn = g.normal * g.normal.transpose();
            // d2W/dx_j^2 = F' n n^T - (F/d)(I - n n^T): the second, geometric term is negative.
            Block b = stiffness * nn;
            if (!psdOnly) b -= (f / g.distance) * (Block::Identity() - nn);
            addBlock(values, diagonalOf(c.i), b, true);
            addBlock(values, diagonalOf(c.j), b, true);
            addBlock(values, &pairOffset_[3 * k], -b, false);
        });
        forEachWallContact(scene, [&](std::size_t k, int particle, const WallGap& g, double delta) {
            double f, stiffness;
            wallLaw(k).forceAndStiffness(2.0 * delta, f, stiffness);
            const Block nn = g.normal * g.normal.transpose();
            // W(2 delta)/2 has second derivative 2 F'(2 delta); a concave die adds a positive curvature term.
            Block b = 2.0 * stiffness * nn;
            if (g.curvature > 0.0) {
                Block transverse = Block::Zero();
                transverse(0, 0) = transverse(1, 1) = 1.0;
                b += f * g.curvature * (transverse - nn);
            }
            addBlock(values, diagonalOf(particle), b, true);
        });
    });
}

}  // namespace compacta
