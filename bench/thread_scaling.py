"""Threads of the energy evaluation: one punch step from the last record of a `compacta compact` recording, solved
with 1, 2, ... threads (compacta.set_threads); wall and CPU seconds per L-BFGS iteration, and whether the end
state is the same bits (studies/solver_onset.md, "Threads"). Run it on idle cores: OpenMP's threads spin at
their barriers, so on a machine whose cores are busy the wall time measures the other processes.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/thread_scaling.py run.h5 --threads 1 2
"""
from __future__ import annotations

import argparse
import hashlib
import os
import sys
import tempfile
import time

import numpy as np

import compacta as cp
from compacta import resume

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from path_study import cpu_seconds  # noqa: E402  (CPU seconds of this process)


def one_step(recording, threads, out):
    cp.set_threads(threads)
    scene = resume.resume_scene(recording, out=out, rho_max=0.99)
    cpu0, wall0 = cpu_seconds(), time.perf_counter()
    scene.run(1)
    cpu, wall = cpu_seconds() - cpu0, time.perf_counter() - wall0
    digest = hashlib.sha1(np.ascontiguousarray(scene.positions).tobytes()).hexdigest()[:16]
    return scene.relaxation["iterations"], wall, cpu, digest


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    args = p.parse_args()
    print("| threads | L-BFGS iterations | wall [s] | CPU [s] | wall per iteration [ms] | speed-up (wall) "
          "| positions |")
    print("|---|---|---|---|---|---|---|")
    first = None
    with tempfile.TemporaryDirectory() as folder:
        for k, n in enumerate(args.threads):
            its, wall, cpu, digest = one_step(args.recording, n, os.path.join(folder, f"step{k}.h5"))
            first = first or (wall, digest)
            print(f"| {n} | {its} | {wall:.2f} | {cpu:.2f} | {1e3 * wall / max(its, 1):.3f} | {first[0] / wall:.2f} "
                  f"| {'same bits' if digest == first[1] else 'DIFFERENT'} ({digest}) |", flush=True)
    cp.set_threads(1)


if __name__ == "__main__":
    main()
