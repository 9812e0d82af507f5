"""Is the cost of the unjammed steps just below the jamming onset the vanishing stiffness of the law at zero
overlap? An unjammed solve ends when every overlap is below gamma/(2R) = 1e-9; with F ~ gamma^1.5 (Storakers
m = 1, Hertz) a contact's stiffness falls as gamma^0.5 while its overlap closes. This continues one recorded
unjammed state (a `compacta compact` recording, from its last record, with its settings) to --rho-max once
with each law given by --m (m = 1e6 is nearly linear, F ~ gamma^(1 + 5e-7), whose stiffness does not vanish),
and prints the L-BFGS iterations of every step. Both laws have the same unjammed equilibria (no overlap) but
not the same path, so only the steps until the first jammed one compare like with like.

    build/bin/compacta compact --preset 6k --seed 1 --m 1 --rho-max 0.605 --out 6k_pre.h5
    PYTHONPATH=build/python:py /usr/bin/python3 bench/unjammed_law_probe.py 6k_pre.h5 --rho-max 0.612 --m 1 1e6
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile

import h5py

from compacta.compaction import punch_steps
from compacta.resume import resume_scene


def continue_with_law(recording: str, m: float, rho_max: float, folder: str) -> list[dict]:
    """The steps from the recording's last state to rho_max with the Storakers exponent m."""
    source = os.path.join(folder, f"from_m{m:g}.h5")
    shutil.copy(recording, source)
    with h5py.File(source, "r+") as f:
        if f["parameters"].attrs.get("law") not in ("storakers", b"storakers"):
            raise SystemExit(f"{recording}: the probe changes the Storakers exponent; the recording is not Storakers")
        f["parameters"].attrs["m"] = m
    scene = resume_scene(source, out=os.path.join(folder, f"continued_m{m:g}.h5"), rho_max=rho_max)
    steps = []
    for s in punch_steps(scene):
        r = s.relaxation
        steps.append({"step": s.step, "rho": s.measure()["density"], "iterations": r["iterations"],
                      "jammed": r["jammed"], "seconds": r["seconds"]})
        print(f"m = {m:g}: step {s.step} rho {steps[-1]['rho']:.5f} iterations {r['iterations']} "
              f"jammed {int(r['jammed'])} solve {r['seconds']:.1f} s", flush=True)
    return steps


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording", help="a `compacta compact` recording whose last state is unjammed")
    ap.add_argument("--rho-max", type=float, required=True, help="continue to this density")
    ap.add_argument("--m", type=float, nargs="+", default=[1.0, 1e6], help="Storakers exponents to compare")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for m in args.m:
            steps = continue_with_law(args.recording, m, args.rho_max, folder)
            first_jammed = next((k for k, s in enumerate(steps) if s["jammed"]), len(steps))
            unjammed = steps[:first_jammed]
            print(f"m = {m:g}: {len(unjammed)} unjammed steps before the first jammed one, "
                  f"{sum(s['iterations'] for s in unjammed)} iterations (worst "
                  f"{max((s['iterations'] for s in unjammed), default=0)}); all {len(steps)} steps "
                  f"{sum(s['iterations'] for s in steps)} iterations", flush=True)


if __name__ == "__main__":
    main()
