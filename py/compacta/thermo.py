"""Thermo output of a scene script: `scene.run_until(done, thermo=20)` prints a line every 20 steps, as
LAMMPS' thermo keyword does, so that a long run shows where it is and how fast it goes."""
from __future__ import annotations

import sys
import time

from .steps import last_step

HEADER = f"{'step':>6} {'rho':>7} {'sigma_up[Pa]':>12} {'iter':>6} {'residual':>9} {'elapsed[s]':>10}"


def line(scene, started: float) -> str:
    """One thermo line of the scene's last completed step (steps count from 0: compaction.last_step)."""
    try:
        m = scene.measure()
        rho, sigma = f"{m['density']:7.4f}", f"{m['sigma_upper']:12.4e}"
    except (ValueError, RuntimeError, KeyError):      # no die: no density or punch stress to show
        rho, sigma = f"{'-':>7}", f"{'-':>12}"
    r = scene.relaxation
    return (f"{last_step(scene):6d} {rho} {sigma} {int(r['iterations']):6d} {float(r['residual']):9.2e} "
            f"{time.perf_counter() - started:10.1f}")


def run_until(scene, predicate, max_steps: int, every: int, stream=None) -> int:
    """Scene.run_until's loop, the same steps in the same order, with a thermo line every `every` steps and
    after the last one."""
    if every < 1:
        raise ValueError(f"thermo must be a positive number of steps, got {every}")
    if max_steps < 0:
        raise ValueError("Scene.run_until: max_steps must be >= 0")
    out = stream or sys.stdout
    started = time.perf_counter()
    print(HEADER, file=out, flush=True)
    done = 0
    while done < max_steps and not predicate(scene):
        if not scene.advance():
            break
        done += 1
        if done % every == 0:
            print(line(scene, started), file=out, flush=True)
    if done % every:
        print(line(scene, started), file=out, flush=True)
    return done
