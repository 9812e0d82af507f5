#pragma once
#include "core/Engine.hpp"
#include "core/Parameters.hpp"

namespace compacta {

class Scene;

// Compresses (or dilates) a periodic cell isotropically and affinely: each step scales the cell lengths and
// every centre by 1 - strain (so the lattice images of every pair scale with it and the candidate lists stay
// valid), and the relaxation after it finds the new equilibrium. Stops the run once the target packing
// fraction or pressure is reached; the last step is shortened so a packing-fraction target is hit exactly.
// A negative strain dilates: the targets are then reached from above.
class IsotropicCompression final : public Engine {
public:
    struct Params {
        double strain = 0.0;                 // per step, in (-0.5, 0.5) and not 0; > 0 compresses
        double targetPackingFraction = 0.0;  // stop at this packing fraction (0: none)
        double targetPressure = 0.0;         // [Pa] stop when the virial pressure reaches it (0: none)

        // The one declaration of these fields (core/Parameters.hpp).
        template <class Visitor>
        static void declare(Visitor& v) {
            v(&Params::strain, "strain", Range::open(-0.5, 0.5),
              "cell strain per step, not 0: > 0 compresses, < 0 dilates");
            v(&Params::targetPackingFraction, "target_packing_fraction", Range::closedOpen(0.0, 1.0),
              "stop at this packing fraction (0: none)");
            v(&Params::targetPressure, "target_pressure", Range::atLeast(0.0),
              "[Pa] stop when the virial pressure reaches it (0: none)");
        }
    };
    explicit IsotropicCompression(Params p, std::string label = "");
    void run(Scene& scene) override;
    const char* typeName() const override { return "IsotropicCompression"; }
    bool done() const { return done_; }
    const Params& params() const { return params_; }
    bool targetReached(Scene& scene) const;

private:
    Params params_;
    bool done_ = false;
};

}  // namespace compacta
