"""Reference scene: a Storakers (m = 5) die compaction of a small ballistic bed.

Run it with `build/bin/compacta run scenes/die_compaction.py [OUT.h5]`. It reads like every compacta scene:
a bed, a Scene with a contact law, an engine list, a run, and a recording to analyse afterwards.
"""
import sys

import compacta as cp

out = sys.argv[1] if len(sys.argv) > 1 else "die_compaction.h5"

# Ballistic deposition in a 3.5 mm die; cached on disk, so a second run starts at once.
bed = cp.presets.cached_deposit(n=300, die_diameter=3.5e-3, radius=220e-6, seed=1)

# The die: lower punch at z = 0, upper punch at the top of the bed, a flat-treated cylindrical wall.
scene = cp.Scene.die(bed, law=cp.StorakersPlastic(kappa=245e9, m=5))

scene.engines = [
    # The reference path, the punch's defaults (compacta compact takes the same): the upper punch goes down by
    # 0.1 % of the gap per step while the bed is unjammed, then 10^0.1 more per jammed step back to 1.6 %;
    # particles mapped affinely; stop at rho = 0.85 (doc/physics.md, studies/physics_validation.md).
    cp.PunchController(until=cp.density(0.85), label="punch"),
    # Candidate pairs within a skin of 0.3 R from a cell grid, rebuilt only when something moved skin/2;
    # search="triangulation" takes them from the CGAL regular triangulation instead (same pairs, slower).
    cp.NeighbourCollider(search="grid", label="collider"),
    # Static equilibrium at every step: max net force / mean contact force <= 1e-9, by L-BFGS (the fastest
    # measured; cp.FireRelaxation is FIRE and cp.NewtonRelaxation the Newton solver, same criterion).
    cp.LbfgsRelaxation(label="relax"),
    # Everything, flushed after each step.
    cp.Hdf5Recorder(out, fields=["positions", "contacts", "walls", "punch", "solver"],
                    parameters={"scene": "die_compaction"}),
]

scene.run_until(lambda s: s["punch"].done, thermo=20)     # a line every 20 steps: where the run is

state = scene.measure()
print(f"{scene.step} steps (recorded as steps 0..{scene.step - 1}): rho = {state['density']:.4f}, sigma_up = {state['sigma_upper']:.4e} Pa, "
      f"sigma_low = {state['sigma_lower']:.4e} Pa; recorded in {out}")
