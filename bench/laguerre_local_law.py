"""Where the local contact law stops conserving volume on recorded compactions (studies/laguerre_cells.md):
for the records nearest the given densities, the union solid fraction, the bulk mean local density, the
fraction of particles whose sphere volume exceeds their Laguerre cell's (all, bulk, near-wall) and the mean
displaced volume over the sphere volume.

    OMP_NUM_THREADS=1 PYTHONPATH=build/python:py /usr/bin/python3 bench/laguerre_local_law.py RUN.h5 [...] \
        --rho 0.80 0.85 0.88 0.90 0.92 0.94 0.95
"""
from __future__ import annotations

import argparse

import numpy as np

import compacta


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recordings", nargs="+")
    parser.add_argument("--rho", type=float, nargs="+", default=[0.80, 0.85, 0.88, 0.90, 0.92, 0.94, 0.95])
    args = parser.parse_args()
    print("| recording | m | rho | union solid fraction | bulk local density | violating: all | bulk | near wall | "
          "displaced / sphere |")
    print("|---|---|---|---|---|---|---|---|---|")
    for path in args.recordings:
        with compacta.open(path) as rec:
            density = rec.observables["density"]
            records = sorted({int(np.argmin(np.abs(density - rho))) for rho in args.rho})
            for k in records:
                s = rec[k]
                cells, bulk = s.laguerre, s.bulk
                bad = cells.violates
                print(f"| {path.split('/')[-1]} | {rec.parameters.get('m', '?'):g} | {s.rho:.4f} | "
                      f"{cells.ball_volume.sum() / cells.die_volume:.4f} | {np.nanmean(cells.local_density[bulk]):.4f} | "
                      f"{100 * bad.mean():.1f} % | {100 * bad[bulk].mean():.1f} % | {100 * bad[~bulk].mean():.1f} % | "
                      f"{np.mean(cells.displaced_volume / cells.sphere_volume):.4f} |", flush=True)


if __name__ == "__main__":
    main()
