"""Time full die compactions and append their table to studies/performance.md (or --out).

Each run compacts a cached ballistic bed with the engine list `compacta compact` builds
(compacta.compaction.build_scene: punch, collider, relaxation; no recorder) and reports wall and CPU time, steps, solver iterations, energy evaluations, Newton's linear solves, where the solve time
went (assembly, factorization, linear solves, collider) and the peak resident memory of the run. Each run
is a separate process, so peak memory is the run's own.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/compaction_speed.py --beds 300:3.5e-3 1000:5.4e-3 \
        --m 1 10 --strain 1.6e-2 --rho 0.95 --timeout 900 [--relaxation fire lbfgs newton] [--neighbours grid triangulation]
    (--beds also takes preset names: 6k 20k 40k)
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
DOC = os.path.join(HERE, "..", "studies", "performance.md")

WORKER = r"""
import json, resource, sys, time
import compacta as cp
from compacta.compaction import CompactionSettings, SolverWork, build_scene, punch_steps
spec, m, strain, rho, tol, method, neighbours = (sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]),
                                                 float(sys.argv[5]), sys.argv[6], sys.argv[7])
bed = cp.presets.bed_from_spec(spec, seed=1)
settings = CompactionSettings(strain_increment=strain, rho_max=rho, tol=tol, relaxation=method, neighbours=neighbours)
scene = build_scene(bed, cp.StorakersPlastic(kappa=245e9, m=m), settings)
work = SolverWork()
wall, cpu = time.perf_counter(), time.process_time()
for _ in punch_steps(scene):
    work.add(scene.relaxation)
    print(json.dumps({"progress": scene.step, "rho": scene.measure()["density"]}), flush=True)
out = dict(work.totals, n=bed.n, steps=scene.step, worst_iterations=work.worst_iterations,
           rho=scene.measure()["density"],
           wall=time.perf_counter() - wall, cpu=time.process_time() - cpu,
           peak_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
print(json.dumps({"result": out}), flush=True)
"""


def run_one(spec, m, strain, rho, tol, timeout, method, neighbours):
    env = dict(os.environ)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")  # the targets are for one core
    proc = subprocess.Popen([sys.executable, "-c", WORKER, spec, str(m), str(strain), str(rho), str(tol), method,
                             neighbours],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    start = time.perf_counter()
    last = {}
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        stdout, stderr = proc.communicate()
        status = f"timed out after {timeout:.0f} s"
    else:
        status = "ok" if proc.returncode == 0 else f"failed: {stderr.strip().splitlines()[-1] if stderr.strip() else proc.returncode}"
    for line in stdout.splitlines():
        record = json.loads(line)
        if "result" in record:
            return dict(record["result"], status=status, spec=spec, m=m, method=method, neighbours=neighbours)
        last = record
    return {"status": status, "spec": spec, "m": m, "method": method, "neighbours": neighbours, "steps": last.get("progress", 0), "rho": last.get("rho", float("nan")),
            "wall": time.perf_counter() - start}


def table(rows, args):
    lines = [f"Storakers kappa = 245 GPa, strain {args.strain} per step, to rho = {args.rho}, tol {args.tol}; "
             f"measured {time.strftime('%Y-%m-%d')} by", "",
             "    PYTHONPATH=build/python:py /usr/bin/python3 bench/compaction_speed.py " + " ".join(sys.argv[1:]), "",
             "| bed | N | m | method | neighbours | status | steps | final rho | wall [s] | cpu [s] | Newton / L-BFGS its "
             "| FIRE steps | worst step | energy evaluations | linear solves | assembly [s] | factor [s] | solves [s] | collider [s] | peak RSS [MB] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r.get("method") == "fire" and "iterations" in r:  # FireRelaxation counts its steps as iterations
            r = dict(r, fire_iterations=r["iterations"], iterations=0)

        def f(key, fmt="{:.1f}"):
            return fmt.format(r[key]) if key in r else "–"
        lines.append(f"| {r['spec']} | {r.get('n', '–')} | {r['m']:g} | {r.get('method', 'newton')} | {r.get('neighbours', 'triangulation')} | {r['status']} | {r.get('steps', '–')} | "
                     f"{f('rho', '{:.4f}')} | {f('wall')} | {f('cpu')} | {f('iterations', '{:.0f}')} | {f('fire_iterations', '{:.0f}')} | "
                     f"{r.get('worst_iterations', '–')} | {f('energy_evaluations', '{:.0f}')} | {f('linear_solves', '{:.0f}')} | {f('assembly_seconds')} | "
                     f"{f('factor_seconds')} | {f('linear_solve_seconds')} | {f('collider_seconds')} | {f('peak_mb', '{:.0f}')} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--beds", nargs="+", default=["300:3.5e-3", "1000:5.4e-3"],
                    help="N:D pairs (R = 220 um) or preset names")
    ap.add_argument("--m", nargs="+", type=float, default=[1.0, 10.0])
    ap.add_argument("--strain", type=float, default=1.6e-2)
    ap.add_argument("--rho", type=float, default=0.95)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--relaxation", nargs="+", default=["fire"], choices=["fire", "newton", "lbfgs"])
    ap.add_argument("--neighbours", nargs="+", default=["grid"], choices=["grid", "triangulation"])
    ap.add_argument("--timeout", type=float, default=900.0, help="per run [s]")
    ap.add_argument("--out", default=DOC)
    args = ap.parse_args()
    rows = []
    for spec in args.beds:
        for m in args.m:
            for method in args.relaxation:
                for neighbours in args.neighbours:
                    row = run_one(spec, m, args.strain, args.rho, args.tol, args.timeout, method, neighbours)
                    print(row, flush=True)
                    rows.append(row)
    section = table(rows, args)
    with open(args.out, "a") as fh:
        fh.write("\n" + section)
    print(section)


if __name__ == "__main__":
    main()
