#pragma once

namespace compacta {

// What the last static solve did; recorded with every step.
struct RelaxationStats {
    bool converged = false;
    bool jammed = false;          // some contact carries force; otherwise equilibrium is "no overlap"
    int iterations = 0;           // nonlinear (Newton or FIRE) iterations
    long linearIterations = 0;    // CG iterations, or factorizations for a direct solver
    int fireIterations = 0;       // FIRE steps (FireRelaxation, or Newton handing a stalled solve over)
    double residual = 0.0;        // |r|_inf / f_mean (jammed) or max gamma/(2R) (unjammed)
    double meanForce = 0.0;       // [N] mean non-zero contact force f_mean
    double maxOverlapRatio = 0.0; // largest gamma/R over pair and wall contacts (gamma_w = 2 delta)
    int colliderRebuilds = 0;
    double seconds = 0.0;         // wall time of the whole solve
    double assemblySeconds = 0.0;
    double factorSeconds = 0.0;
    double solveSeconds = 0.0;
    double colliderSeconds = 0.0;
};

}  // namespace compacta
