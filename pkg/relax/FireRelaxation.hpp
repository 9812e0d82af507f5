#pragma once
#include "core/Engine.hpp"
#include "pkg/relax/Convergence.hpp"
#include "pkg/relax/EnergyModel.hpp"
#include "pkg/relax/SolverParameters.hpp"

#include <cstddef>
#include <optional>
#include <string>

namespace compacta {

class Scene;

// Brings the bed to static equilibrium at the walls' current positions with FIRE, the damped-dynamics
// minimizer of Bitzek et al. (PRL 97, 170201, 2006) as the jamming literature uses it, by default with the
// FIRE 2.0 refinements of Guenole et al. (Comput. Mater. Sci. 175, 109584, 2020): semi-implicit Euler,
// half a step back and zero velocity when the power F.v turns non-positive, no time-step decrease during
// an initial delay, and a floor under the time step. One of three static solvers behind the same interface
// (with NewtonRelaxation and the default LbfgsRelaxation): same energy (EnergyModel), same convergence
// criterion (pkg/relax/Convergence.hpp), same RelaxationStats. NewtonRelaxation also runs it to finish
// the solves Newton crawls through.
//
// Time step. Every particle has unit mass [kg], so only dt^2 k matters and the path in x does not depend on
// the mass unit. With k_p the stiffness of a particle (sum over its contacts of F', walls 2 F' by the mirror
// convention: the trace of its diagonal Hessian block), Gershgorin bounds the Hessian's largest eigenvalue
// by 2 max k_p, and semi-implicit Euler is stable for dt < 2/sqrt(lambda_max), i.e. dt < sqrt(2)/sqrt(k_max).
// dt0 = dtScale/sqrt(k_max) (0.1: a tenth of the contact period scale) and dt_max = dtMaxFactor dt0
// (13.5, so dt_max = 1.35/sqrt(k_max), just inside the bound: against 10 it saved 21 % of the FIRE steps over
// four test compactions, studies/performance.md). Power-law contacts stiffen as they close, so k_max is
// recomputed every `stiffnessEvery` steps and after every collider rebuild, and dt clipped to the new dt_max.
//
// Displacement cap. When one particle would move more than maxStep R in a step, every velocity is scaled
// down (the global cap of common FIRE codes), so during a rearrangement one fast particle slows the whole
// bed. At 0.01 R that cap was active through most jammed increments; at 0.05 R the 6k bed to rho = 0.95
// (m = 1) took 215 872 FIRE steps instead of 382 344, and four 1000/2000-sphere compactions 22 % fewer
// (studies/performance.md). 0.1 R and no cap gave the same counts as 0.05 R. Correctness does not depend on
// the cap: the collider is refreshed after every step, before the forces are evaluated.
class FireRelaxation final : public Engine {
public:
    struct Params {
        double tol = kDefaultTolerance;  // |r|_inf / f_mean at convergence (as NewtonRelaxation)
        std::optional<int> maxIterations;  // FIRE steps per scene step before ConvergenceError; none: kLimits.budget(N)
        double forceThreshold = 1e-9;   // gamma/(2R) above which a contact counts in f_mean; none: unjammed
        double maxStep = 0.05;          // [R] largest displacement of any particle in one FIRE step (see below)
        int nMin = 5;                   // steps with F.v > 0 before dt may grow and alpha shrink
        double fInc = 1.1;              // dt growth factor
        double fDec = 0.5;              // dt reduction factor when F.v <= 0
        double alphaStart = 0.1;        // velocity mixing parameter after a reset
        double fAlpha = 0.99;           // alpha reduction factor
        double dtScale = 0.1;           // dt0 = dtScale / sqrt(k_max)  [s, unit masses; k_max in N/m]
        double dtMaxFactor = 13.5;      // dt_max = dtMaxFactor dt0
        double dtMinFactor = 0.02;      // dt_min = dtMinFactor dt0 (FIRE 2.0 only)
        int initialDelay = 20;          // FIRE 2.0: steps without dt decrease at the start
        int stiffnessEvery = 100;       // recompute k_max (and dt0, dt_max, dt_min) every this many steps
        bool fire2 = true;              // FIRE 2.0 refinements; false: Bitzek et al. 2006 (Euler integration)
        std::optional<int> stallWindow;  // FIRE steps without progress before ConvergenceError; none: automatic

        // The one declaration of these fields (core/Parameters.hpp).
        template <class Visitor>
        static void declare(Visitor& v) {
            declareSolverFields<Params>(v);
            v(&Params::nMin, "n_min", Range::atLeast(0), "steps with F.v > 0 before dt may grow and alpha shrink");
            v(&Params::fInc, "f_inc", Range::open(1.0, 10.0), "dt growth factor");
            v(&Params::fDec, "f_dec", Range::open(0.0, 1.0), "dt reduction factor when F.v <= 0");
            v(&Params::alphaStart, "alpha_start", Range::open(0.0, 1.0), "velocity mixing parameter after a reset");
            v(&Params::fAlpha, "f_alpha", Range::openClosed(0.0, 1.0), "alpha reduction factor");
            v(&Params::dtScale, "dt_scale", Range::openClosed(0.0, 1.0),
              "dt0 = dt_scale / sqrt(k_max), k_max the stiffest particle's stiffness (unit masses)");
            v(&Params::dtMaxFactor, "dt_max_factor", Range::atLeast(1.0),
              "dt_max = dt_max_factor dt0, with dt_scale dt_max_factor <= 1.4 (explicit stability, sqrt(2))");
            v(&Params::dtMinFactor, "dt_min_factor", Range::openClosed(0.0, 1.0), "dt_min = dt_min_factor dt0 (FIRE 2.0)");
            v(&Params::initialDelay, "initial_delay", Range::atLeast(0), "FIRE 2.0: steps without dt decrease at the start");
            v(&Params::stiffnessEvery, "stiffness_every", Range::atLeast(1), "steps between updates of k_max and dt0");
            v(&Params::fire2, "fire2", "FIRE 2.0 refinements (Guenole et al. 2020); false: Bitzek et al. 2006");
            declareStallWindow<Params>(v);
        }
    };
    explicit FireRelaxation(Params p, std::string label = "");
    // kLimits.budget(N), the budget when Params::maxIterations is not set: max(1 000 000, 25 N) FIRE steps per scene step. The
    // worst increment of a compaction is a jamming-onset one: with 1.6e-2 per step the 6k bed needed up to
    // 159 609 FIRE steps, the 20k bed 218 089, the 40k bed 448 088; the default jamming schedule's unjammed
    // steps just below the onset take up to 191 076 L-BFGS iterations on the 6k bed, and at 5e-4 per step one
    // ran out of a 200 000 budget three times and others took up to 711 560 (studies/performance.md). A solve that makes no progress ends at the
    // stall window long before the budget. LbfgsRelaxation uses the same.
    // kLimits.stallWindow(N), when Params::stallWindow is not set: max(20 000, 2 N) FIRE steps without a new
    // energy low or a halved residual (ProgressWatch, pkg/relax/SolverSupport.hpp). A solve at its
    // round-off floor ends there instead of at the budget; a false alarm only costs a retry at half the
    // increment. No increment of the 6k bed to rho = 0.95 (m = 1, 10) triggers it (studies/performance.md).
    static constexpr AutomaticLimits kLimits{1000000, 25, 20000, 2};
    void run(Scene& scene) override;
    const char* typeName() const override { return "FireRelaxation"; }
    const Params& params() const { return params_; }

private:
    Params params_;
    EnergyModel energy_;
    std::vector<double> stiffness_;  // per particle, scratch of the time-step update
};

}  // namespace compacta
