"""Springback: a die compaction with elastic unloading, then the upper punch withdrawn until it carries no force.

Run it with `build/bin/compacta run scenes/springback.py [OUT.h5]`. The contact law is Storakers' plastic law
with the elastic unloading branch (doc/contact-laws.md): every contact remembers the largest overlap it
reached, and unloads along a stiffer Hertz branch to a residual overlap. The bed keeps most of its plastic
compaction: the gap recovers by the springback, and what is left of the die's radial stress is the residual
stress (frictionless walls and particles let most of it relax as the bed rises). With the path-independent law
(no unloading=) the same withdrawal takes the bed back to the touching state.
"""
import sys

import compacta as cp


def compact_and_withdraw(bed, law, rho=0.85, strain=1.6e-2, withdrawal_strain=2e-4, out=None,
                         max_withdrawal_steps=2000, jamming_increment=1e-3):
    """Compact `bed` to relative density `rho` by punch steps of `strain` x the gap (`jamming_increment` x the
    gap through jamming, the default path of compacta compact), then raise the upper punch by
    `withdrawal_strain` x the loaded gap per step until it carries no force. Returns the loaded and unloaded
    states and the springback (gap recovery / loaded gap)."""
    scene = cp.Scene.die(bed, law=law)
    collider = cp.NeighbourCollider(search="grid", label="collider")
    relax = cp.LbfgsRelaxation(tol=1e-9, label="relax")
    fields = ["positions", "contacts", "walls", "punch", "solver"]
    recorder = [] if out is None else [cp.Hdf5Recorder(out, fields=fields, parameters={"scene": "springback"})]
    scene.engines = [cp.PunchController(strain_increment=strain, jamming_increment=jamming_increment,
                                        until=cp.density(rho), label="punch"), collider, relax, *recorder]
    scene.run_until(lambda s: s["punch"].done)
    loaded = scene.measure()
    loaded_step = scene.step

    scene.engines = [cp.PunchWithdrawal(step=withdrawal_strain * loaded["punch_gap"], label="withdraw"), collider,
                     relax, *recorder]
    scene.run_until(lambda s: s["withdraw"].done, max_steps=max_withdrawal_steps)
    if not scene["withdraw"].done:
        raise RuntimeError(f"the upper punch still carries force after {max_withdrawal_steps} withdrawal steps")
    unloaded = scene.measure()
    return dict(scene=scene, loaded=loaded, unloaded=unloaded, loaded_step=loaded_step,
                withdrawal_steps=scene.step - loaded_step,
                springback=(unloaded["punch_gap"] - loaded["punch_gap"]) / loaded["punch_gap"])


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "springback.h5"
    bed = cp.presets.cached_deposit(n=300, die_diameter=3.5e-3, radius=220e-6, seed=1)
    # A hard metal powder: E/kappa = 200 keeps the elastic part of each overlap a fraction of it.
    law = cp.StorakersPlastic(kappa=1e9, m=5, unloading=cp.ElasticUnloading(E=200e9, nu=0.3))
    result = compact_and_withdraw(bed, law, out=out)
    loaded, unloaded = result["loaded"], result["unloaded"]
    pairs = result["scene"].pair_contacts()
    print(f"loaded in {result['loaded_step']} steps (0..{result['loaded_step'] - 1}): rho = {loaded['density']:.4f}, "
          f"gap = {loaded['punch_gap']:.6e} m, "
          f"sigma_up = {loaded['sigma_upper']:.4e} Pa, die pressure = {loaded['die_pressure']:.4e} Pa")
    print(f"unloaded in {result['withdrawal_steps']} steps ({result['loaded_step']}.."
          f"{result['loaded_step'] + result['withdrawal_steps'] - 1}): gap = {unloaded['punch_gap']:.6e} m "
          f"(springback {100 * result['springback']:.3f} %), rho = {unloaded['density']:.4f}, "
          f"residual die pressure = {unloaded['die_pressure']:.4e} Pa, "
          f"{len(pairs['overlap'])} pair contacts keep a mean overlap of {pairs['overlap'].mean():.3e} m; "
          f"recorded in {out}")
