"""What a tiny campaign costs against what `compacta campaign run --dry-run` estimates for it: the campaign's
CPU (getrusage over the client and its worker processes) and the estimate's parts, as a markdown table.

    OMP_NUM_THREADS=1 PYTHONPATH=build/python:py /usr/bin/python3 bench/campaign_estimate.py --repeat 3

The table is the tests' tiny one (200 spheres to rho = 0.70, one analysed state, m = 1 and 5). CPU seconds
depend on what else the machine does: run it on idle cores, and say the load with the numbers."""
from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "python", "campaign"))

from campaign_support import tiny_table  # noqa: E402
from compacta import campaign  # noqa: E402
from compacta.campaign import cost, table  # noqa: E402


def cpu_seconds() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3, help="campaigns to run (default 3)")
    args = p.parse_args()
    print("| campaign | measured CPU [s] | estimated [s] | measured / estimated | compactions' part [s] |")
    print("|---|---|---|---|---|")
    for k in range(args.repeat):
        with tempfile.TemporaryDirectory() as folder:
            os.environ["COMPACTA_CACHE"] = os.path.join(folder, "beds")
            path = os.path.join(folder, "tiny.toml")
            with open(path, "w") as f:
                f.write(tiny_table((1, 5)))
            runs = table.load(path).runs
            estimated = cost.estimate(runs, workers=1)
            start = cpu_seconds()
            counts = campaign.run(path, os.path.join(folder, "out"), workers=1, echo=open(os.devnull, "w"))
            measured = cpu_seconds() - start
            if counts["done"] != len(runs):
                raise SystemExit(f"campaign {k}: {counts}")
            print(f"| {k} | {measured:.2f} | {estimated['cpu_seconds']:.2f} | {measured / estimated['cpu_seconds']:.2f} "
                  f"| {estimated['compaction_seconds']:.2f} |")
    print(f"\nload average before the last run: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
