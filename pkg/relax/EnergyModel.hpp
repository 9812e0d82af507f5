#pragma once
#include "pkg/contact/PowerLaw.hpp"
#include "pkg/contact/UnloadingLaw.hpp"
#include "pkg/relax/ParticlePairIndex.hpp"

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

namespace compacta {

class Scene;
struct ContactModel;

// The total energy of SPEC 3 over the collider's candidates: Pi(x) = sum W(gamma_ij) + sum W(2 delta)/2,
// its gradient (minus the residual forces) and its sparse Hessian. Laws are resolved once per collider
// rebuild, so evaluation is a tight loop over plain arrays.
//
// Forces are in units of forceUnit(): the stiffness (kappa or E) times the unit-stiffness force of a pair of
// mean-radius spheres at overlap 2R, rounded to an even power of two. The laws the solvers evaluate are thus
// the same numbers whatever the stiffness (kappa or E from 1e-200 to 1e200 Pa give the same iterations and
// positions, bit for bit), forces are of order one, and no solver threshold (round-off estimates, curvature
// tests, time steps) depends on the force scale.
//
// A law with history (StorakersPlastic with ElasticUnloading) is evaluated for the history committed at the
// last converged step, frozen during a step: each contact's force then derives from a potential continuous
// in gamma (UnloadingLaw.hpp), and every solver minimises one energy per step. Its loading branch runs the
// path-independent arithmetic; the branch of unloaded contacts is a pass after it, and contacts that separated
// keep the work they dissipated as a constant, candidates or not. A path-independent law runs none of it.
class EnergyModel {
public:
    struct Evaluation {
        double energy = 0.0;            // [forceUnit m]
        double maxResidual = 0.0;       // [forceUnit] max over particles of |net force|
        double meanForce = 0.0;         // [forceUnit] mean force of force-carrying contacts
        int forceContacts = 0;          // contacts with gamma/(2R) above the force threshold
        double maxRelativeOverlap = 0.0;  // max gamma/(2R), walls with gamma_w = 2 delta
        double maxLoadedOverlap = 0.0;  // the same over the overlap that carries force, gamma - gamma_r (history)
        double maxOverlapRatio = 0.0;   // max gamma/R over pair and wall contacts (gamma_w = 2 delta)
        // No loaded overlap above the force threshold or the step's contact resolution, whichever is larger:
        // the state is unjammed to what the step resolves (doc/physics.md, "The unjammed test and its threshold").
        bool unjammed = true;
        bool finite = true;
    };

    // A contact carries force (counts in f_mean) when gamma/(2R) exceeds this; a state is jammed when some
    // contact exceeds it and the step's contact resolution.
    explicit EnergyModel(double forceThreshold) : forceThreshold_(forceThreshold) {}

    // Resolves laws for the scene's current candidate lists (and a law with history for the committed
    // history). The Hessian pattern follows on the next assembleHessian if the candidates changed: FIRE
    // rebinds after every collider rebuild and never needs it.
    void bind(const Scene& scene, const ContactModel& model);
    bool isBoundTo(const Scene& scene) const;
    // [N]: multiply an Evaluation's forces by it for newtons (1 until bound).
    double forceUnit() const { return forceUnit_; }

    // Energy, gradient (size 3N) and contact statistics at the scene's current positions.
    Evaluation evaluate(const Scene& scene, Eigen::VectorXd& gradient) const;
    double energy(const Scene& scene) const;
    // Hessian (lower triangle, fixed pattern) at the current positions. With psdOnly the negative geometric
    // term of pair contacts is dropped (Gauss-Newton part).
    void assembleHessian(const Scene& scene, bool psdOnly);
    // Per particle, the trace of its diagonal Hessian block without the geometric pair term (sum of F' over
    // its pair contacts, 2 F' over its wall contacts, plus F times the die curvature), without assembling
    // the matrix. Returns the largest.
    double particleStiffness(const Scene& scene, std::vector<double>& k) const;
    Eigen::SparseMatrix<double>& hessian() { return hessian_; }
    // Value index of each diagonal entry, to shift the matrix in place.
    const std::vector<int>& diagonal() const { return diagonal_; }
    long patternVersion() const { return patternVersion_; }
    bool patternStale() const { return patternStale_; }  // candidates changed since the last assembly

private:
    // Per touching pair, the intermediate values of evaluate(): the loop is split into a gather of the
    // touching pairs, a branch-free pass the compiler vectorizes, and the scatter into the gradient.
    struct PairScratch {
        std::vector<int> pair;  // candidate index
        std::vector<double> distance2, reach, overlap, power, scale, force, energy, relative;
        void resize(std::size_t candidates);
        // The threaded evaluation only: per candidate its touching index (-1: apart) and squared distance,
        // per touching pair its gradient term (3 values), per block of candidates its first touching index.
        std::vector<int> touchIndex, blockStart;
        std::vector<double> candidateDistance2, terms;
    };
    // Periodic: separations through the collider's lattice images (Scene::candidateImages); a die scene
    // runs the instantiation without them.
    template <bool Periodic, bool History> Evaluation evaluateIn(const Scene& scene, Eigen::VectorXd& gradient) const;
    template <bool Periodic> std::size_t gatherTouchingPairs(const Scene& scene) const;
    // More than one thread: the same numbers (the same additions in the same order), computed in parallel.
    template <bool Periodic> Evaluation evaluateThreaded(const Scene& scene, Eigen::VectorXd& gradient) const;
    template <bool Periodic> std::size_t gatherTouchingPairsThreaded(const Scene& scene) const;
    void pairForcesThreaded(std::size_t touching) const;
    // f_mean, the unjammed test (against the scene's contact resolution too: it decides that test only, f_mean
    // and the force-carrying contacts stay those above the force threshold), the largest residual.
    void finishEvaluation(const Scene& scene, const Eigen::VectorXd& gradient, double forceSum, Evaluation& ev) const;
    // The wall contacts' energy, gradient and statistics (after the pairs'); returns how many touching wall
    // contacts have history.
    template <bool History>
    std::size_t addWallContacts(const Scene& scene, Eigen::VectorXd& gradient, Evaluation& ev,
                                double& forceSum) const;
    // Force, energy and F/d of the touching pairs first .. first + length - 1 of the scratch (the serial pass
    // takes them all; the threaded one a block each).
    void pairForces(std::size_t first, std::size_t length) const;
    // History: the unloaded pairs' branch over the plastic values of pairForces (returns how many touching
    // pairs have history), and the energy of contacts with history that do not touch (the candidates' only
    // if some pair, or wall contact, is apart).
    std::size_t unloadingForces(std::size_t touching) const;
    template <bool Periodic> double separatedEnergy(const Scene& scene, bool pairsApart, bool wallsApart) const;
    void bindHistory(const Scene& scene, const ContactModel& unitModel, double toUnit);
    void addDetachedPairs(const Scene& scene, const ContactModel& unitModel, double modulus, double toUnit);
    void addDetachedWalls(const Scene& scene, const ContactModel& unitModel, double modulus, double toUnit);
    // Calls body(pairLaw, wallLaw) with accessors from candidate index to its law: the PowerLaws of a
    // path-independent law, the UnloadingLaws of a law with history.
    template <class Body> decltype(auto) withLaws(Body&& body) const;
    void buildPattern(const Scene& scene);
    int entryIndex(int row, int col) const;

    double forceThreshold_;
    double forceUnit_ = 1.0;
    std::vector<PowerLaw> pairLaws_;
    std::vector<PowerLaw> wallLaws_;
    bool uniformLaw_ = false;       // one pair law for every candidate (equal radii): the vectorized fast path
    bool history_ = false;          // the law keeps history: the members below are in use
    std::vector<UnloadingLaw> pairHistory_;  // per candidate, for the committed history
    std::vector<double> pairMaxOverlap_;     // per candidate, its gamma_max: the hot loops test this first
    std::vector<UnloadingLaw> wallHistory_;
    std::vector<int> historyPairs_;  // candidates with history (gamma_max > 0)
    std::vector<int> historyWalls_;
    double detachedEnergy_ = 0.0;   // floors of the history entries that are no candidate (walls halved)
    long boundHistory_ = -1;        // ContactHistory::version() of the bound history
    mutable PairScratch scratch_;   // scratch of the const evaluate(); an EnergyModel serves one solver
    mutable ParticlePairIndex particlePairs_;  // for the threaded scatter, built on its first use after a rebind
    mutable long particlePairsBuild_ = -1;     // the collider build it was made for
    std::vector<int> pairOffset_;  // per pair, per column k of block (j, i): value index of row 3j
    std::vector<int> diagonal_;
    Eigen::SparseMatrix<double> hessian_;
    long boundBuild_ = -1;
    std::size_t boundParticles_ = 0;
    long patternVersion_ = 0;
    bool patternStale_ = true;
};

}  // namespace compacta
