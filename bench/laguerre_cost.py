"""The cost and the tiling of the Laguerre cells on recorded states (studies/laguerre_cells.md).

For each recording and each chosen record: the wall and CPU time of compacta.stats.LaguerreCells().compute (the best of --repeat; and its
two C++ parts: the regular triangulation with the pores, the cells), the tiling error sum V / V_die - 1, the
solid fraction of the union of the spheres, the violating fraction, and with --facets-check the largest change
of a cell volume when the wall has 4 x more facets. --affine-rho RHO adds, for each chosen record, the same
state squeezed affinely along the axis to the nominal density RHO (z and the punch gap scaled, no
relaxation): an overlap pattern of a deep compaction for the cost, where no recording reaches it.

    OMP_NUM_THREADS=1 PYTHONPATH=build/python:py /usr/bin/python3 bench/laguerre_cost.py RUN.h5 [...] \
        --records 0 -1 --repeat 3 [--facets-check] [--affine-rho 0.95]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import compacta
from compacta.stats import laguerre


def measure(state, repeat: int, facets_check: bool) -> dict:
    walls, cpus, parts = [], [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        cells = laguerre.LaguerreCells().compute(state)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        parts.append((cells.seconds["triangulation"], cells.seconds["cells"]))
    best = int(np.argmin(walls))
    row = {"n": state.n, "rho": state.rho, "wall_s": walls[best], "cpu_s": min(cpus),
           "triangulation_s": parts[best][0], "cells_s": parts[best][1], "tiling": cells.volume.sum() / cells.die_volume - 1,
           "solid": cells.ball_volume.sum() / cells.die_volume, "violating": float(cells.violates.mean())}
    if facets_check:
        fine = laguerre.LaguerreCells(facets=4 * cells.facets).compute(state)
        row["facets_dv"] = float(np.max(np.abs(fine.volume - cells.volume) / cells.volume))
        row["facets_dphi"] = float(np.nanmax(np.abs(fine.local_density - cells.local_density)))
    return row


def squeezed(state, rho: float):
    """The state compressed affinely along z (from the lower punch) to nominal density rho."""
    from compacta.inspection.state import State
    scale = state.rho / rho
    p = state.positions.copy()
    p[:, 2] = state.lower_z + (p[:, 2] - state.lower_z) * scale
    upper = state.lower_z + (state.upper_z - state.lower_z) * scale
    return State(p, state.radii, state.pair_table, state.wall_table, observables={"density": rho},
                 wall_names=state.wall_names, die_radius=state.die_radius, lower_z=state.lower_z, upper_z=upper,
                 step=state.step)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recordings", nargs="+")
    parser.add_argument("--records", type=int, nargs="+", default=[0, -1])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--facets-check", action="store_true")
    parser.add_argument("--affine-rho", type=float)
    args = parser.parse_args()
    print("| recording | N | rho | wall [s] (best of {}) | CPU [s] | triangulation + pores [s] | cells [s] | "
          "sum V / V_die - 1 | union solid fraction | V_sphere > V_cell |{}".format(
              args.repeat, " max dV/V, 4x facets | max d(local density) |" if args.facets_check else ""))
    print("|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if args.facets_check else ""))
    for path in args.recordings:
        with compacta.open(path) as rec:
            for k in args.records:
                states = [(rec[k], "")]
                if args.affine_rho:
                    states.append((squeezed(rec[k], args.affine_rho), " (affine)"))
                for state, note in states:
                    r = measure(state, args.repeat, args.facets_check)
                    extra = f" {r['facets_dv']:.2g} | {r['facets_dphi']:.2g} |" if args.facets_check else ""
                    print(f"| {path.split('/')[-1]} | {r['n']} | {r['rho']:.4f}{note} | {r['wall_s']:.3f} | {r['cpu_s']:.3f} | "
                          f"{r['triangulation_s']:.3f} | {r['cells_s']:.3f} | {r['tiling']:.1e} | "
                          f"{r['solid']:.4f} | {100 * r['violating']:.1f} % |{extra}", flush=True)


if __name__ == "__main__":
    main()
