"""Where a compaction's solver time goes: the steps at the jamming point against all the others.

For each done run: the solver's seconds and L-BFGS iterations of the second-last and the last unjammed step
and of the first loaded one (the steps whose end states are those records), and the seconds of all other
steps; then the run's total. Seconds are the recording's solve_seconds: wall seconds of the step's solve, on a
core the campaign shares with its other worker (and with anything else that ran), so the iterations are the
measure of the work; a step lost when a campaign was stopped part-way was computed again and is not in
the sums.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/onset_cost.py study/
"""
from __future__ import annotations

import argparse

import numpy as np

import compacta
from done_runs import onset_records, runs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sources", nargs="+", help="campaign directories or analysis JSON files")
    ap.add_argument("--beds", nargs="+", default=None, help="only the runs of these beds (the name's prefix)")
    args = ap.parse_args()
    print("| run | steps | second-last unjammed step: s (iterations) | last unjammed step | first loaded step | "
          "all other steps: s | total: s |")
    print("|---|---|---|---|---|---|---|")
    for name, analysis, path in runs(args.sources):
        if args.beds and name.split("-", 1)[0] not in args.beds:
            continue
        last_unjammed, _ = onset_records(analysis)
        with compacta.open(path) as rec:
            seconds = np.asarray(rec.observables["solve_seconds"], float)
            iterations = np.asarray(rec.observables["iterations"], float)
        chosen = [last_unjammed - 1, last_unjammed, last_unjammed + 1]
        other = seconds.sum() - seconds[chosen].sum()
        cells = " | ".join(f"{seconds[k]:,.0f} ({iterations[k]:,.0f})".replace(",", " ") for k in chosen)
        print(f"| {name.rsplit('-', 1)[0]} | {seconds.size} | {cells} | {other:,.0f} | {seconds.sum():,.0f} |"
              .replace(",", " "))


if __name__ == "__main__":
    main()
