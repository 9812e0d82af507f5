"""Compact the same deposited bed with YADE 2023.02a and with compacta, and report side by side.

Re-run the compacta side only, against YADE results already cached in --out-dir (the usual case after a
change to compacta's solver; YADE's runs take ~15 min each and do not change):

    PYTHONPATH=build/python:py /usr/bin/python3 bench/vs_yade.py --skip-yade [--beds 2000 6k] [--timeout 1200]

Full run (needs YADE: `apt-get install -y yade` on Debian/Ubuntu; it is never a dependency of compacta):

    PYTHONPATH=build/python:py /usr/bin/python3 bench/vs_yade.py [--beds 2000 6k]    [--yade-only: YADE, no report]

YADE's punch speed defaults to 0.08 m/s (2000 bed) and 1.5 m/s (6k bed): about 15 min of single-threaded
YADE each on the benchmark machine (studies/vs_yade.md has the measured runs).

For each bed (2000: a 2000-sphere ballistic bed, D = 10 mm, R = 220 um, seed 1; 6k: the preset, 6512
spheres, same die) the script
  1. takes the bed from compacta's deposition cache (compacta.presets) and writes its centres to
     <out-dir>/bed_<bed>.json, which bench/yade_die.py reads and creates with utils.sphere (neither engine
     deposits for the other; the YADE result records the bed's digest and --skip-yade checks it);
  2. unless --skip-yade, runs `yade -j1 -n -x bench/yade_die.py ...` (single thread): constant punch speed
     from the bed top to rho = 0.85, states recorded at --states, punch stopped and the bed relaxed to
     unbalancedForce() < 1e-4 at --relax-at; results in <out-dir>/yade_<bed>.json, log in yade_<bed>.log;
  3. runs compacta in a subprocess limited to --timeout seconds: law_from("hertz", E=10e9, nu=0.3),
     build_scene with CompactionSettings() as it is (strain increment 1.6e-2, tol 1e-9, L-BFGS, grid neighbours;
     --relaxation lbfgs|newton|fire overrides the solver; the JSON records the settings used)
     to rho = 0.85; per step sigma_up, sigma_low, the solver's |r|_inf/f_mean and YADE's measures computed
     on compacta's state (mean and max over particles of |net force|, over the mean force of all
     touching contacts, walls included: utils.unbalancedForce() and unbalancedForce(True));
     results in <out-dir>/compacta_<bed>.json (partial, with the state reached, if it times out);
  4. prints the comparison and writes it as markdown to <out-dir>/vs_yade_<bed>.md (studies/vs_yade.md quotes it).
compacta's sigma at YADE's densities is interpolated between the two compacta steps that bracket it
(log-linear in sigma, linear in rho), and the residuals quoted are the larger of those two steps'.

Wall conventions: bench/yade_die.py --walls matched (default) gives YADE's punches and die facets the
stiffness of compacta's mirror convention (checked by `yade -n -x bench/yade_die.py --check-walls`);
--yade-walls native uses YADE's own utils.wall / facet contacts (2.8x / 2.4x softer), as in the baseline.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
YADE_SCRIPT = os.path.join(HERE, "yade_die.py")

BEDS = {
    "2000": dict(n=2000, die_diameter=10e-3, radius=220e-6),
    "6k": dict(n=6512, die_diameter=10e-3, radius=220e-6),  # = compacta.presets.PRESETS["6k"]
}
# Punch speeds [m/s] that keep a single-threaded YADE run near 15 minutes on the 2-core benchmark machine
# (dt = 8.8e-8 s: 0.08 m/s = 3.2e-5 R per step, 1.5 m/s = 6.0e-4 R per step).
YADE_VELOCITY = {"2000": 0.08, "6k": 1.5}
STATES = [0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.85]
E, NU = 10e9, 0.3

INSTALL_HINT = ("YADE is not installed (no `yade` on PATH). It is needed only for this benchmark, never by "
                "compacta. On Debian/Ubuntu install it with\n\n    apt-get install -y yade    "
                "(as root; run `apt-get update` first if the package is not found)\n\nor re-run with "
                "--skip-yade to reuse YADE results cached in the output directory.")

WORKER = r"""
import json, resource, sys, time
import numpy as np
import compacta as cp
from compacta.compaction import CompactionSettings, build_scene, law_from, punch_steps
import dataclasses
bed_file, rho_max, E, nu, relaxation = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
with open(bed_file) as fh:
    b = json.load(fh)
bed = cp.Bed(np.array(b["positions"]), b["radius"], b["die_diameter"], seed=b.get("seed"), method="ballistic")
settings = CompactionSettings(rho_max=rho_max)
if relaxation != "default":
    settings.relaxation = relaxation
scene = build_scene(bed, law_from("hertz", E=E, nu=nu), settings)
print(json.dumps({"settings": dict(dataclasses.asdict(settings), law=f"hertz E={E:g} nu={nu:g}",
                                   engines=[type(e).__name__ for e in scene.engines])}), flush=True)
n = bed.n

def yade_measures():
    pc, wc = scene.pair_contacts(), scene.wall_contacts()
    net = np.zeros((n, 3))
    fp = pc["force"][:, None] * pc["normal"]          # on j, along n_ij (i -> j); -fp on i
    fw = wc["force"][:, None] * wc["normal"]          # on the particle, from the wall into the bed
    for d in range(3):
        net[:, d] = (np.bincount(pc["j"], fp[:, d], n) - np.bincount(pc["i"], fp[:, d], n)
                     + np.bincount(wc["particle"], fw[:, d], n))
    forces = np.concatenate([pc["force"], wc["force"]])
    if forces.size == 0 or forces.mean() == 0:
        return float("nan"), float("nan"), 0
    norm = np.linalg.norm(net, axis=1)
    return float(norm.mean() / forces.mean()), float(norm.max() / forces.mean()), int(forces.size)

def record(kind):
    m = scene.measure()
    r = scene.relaxation
    mean_u, max_u, contacts = yade_measures()
    return {kind: scene.step, "rho": m["density"], "solid_fraction": m["solid_fraction"], "gap": m["punch_gap"],
            "sigma_up": m["sigma_upper"], "sigma_low": m["sigma_lower"], "die_pressure": m["die_pressure"],
            "residual": r["residual"], "mean_force": r["mean_force"], "converged": r["converged"], "jammed": r["jammed"],
            "iterations": r["iterations"], "fire_iterations": r["fire_iterations"],
            "yade_unbalanced": mean_u, "yade_unbalanced_max": max_u, "contacts": contacts,
            "wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}

wall, cpu = time.perf_counter(), time.process_time()
print(json.dumps(record("start")), flush=True)
wall, cpu = time.perf_counter(), time.process_time()
try:
    for _ in punch_steps(scene):
        print(json.dumps(record("step")), flush=True)
except cp.CompactaError as err:
    print(json.dumps({"error": f"{type(err).__name__}: {err}"}), flush=True)
    sys.exit(3)
print(json.dumps({"result": {"n": n, "steps": scene.step, "wall": time.perf_counter() - wall,
                             "cpu": time.process_time() - cpu,
                             "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}}), flush=True)
"""


# ----------------------------------------------------------------------------------------------- the bed
def make_bed(name):
    from compacta import presets
    p = BEDS[name]
    return presets.cached_deposit(p["n"], p["die_diameter"], p["radius"], seed=1)


def bed_digest(positions) -> str:
    import numpy as np
    return hashlib.sha1(np.ascontiguousarray(positions, dtype="<f8").tobytes()).hexdigest()


def write_bed(bed, name, path):
    data = {"name": name, "n": bed.n, "radius": bed.radius, "die_diameter": bed.die_diameter, "seed": bed.seed,
            "method": bed.method, "algorithm_version": bed.info.get("algorithm_version"),
            "digest": bed_digest(bed.positions), "positions": bed.positions.tolist()}
    with open(path, "w") as fh:
        json.dump(data, fh)
    return data["digest"]


# ----------------------------------------------------------------------------------------------- YADE
def run_yade(name, bed_file, out_json, args):
    yade = shutil.which("yade")
    if yade is None:
        print(INSTALL_HINT, file=sys.stderr)
        sys.exit(2)
    velocity = args.yade_velocity if args.yade_velocity else YADE_VELOCITY[name]
    cmd = [yade, "-j1", "-n", "-x", YADE_SCRIPT, "--bed", bed_file, "--out", out_json,
           "--velocity", repr(velocity), "--walls", args.yade_walls, "--segments", str(args.segments),
           "--rho-final", repr(args.rho), "--states", *map(repr, args.states),
           "--relax-at", *map(repr, args.relax_at), "--relax-tol", repr(args.relax_tol),
           "--relax-seconds", repr(args.relax_seconds)]
    log = os.path.join(args.out_dir, f"yade_{name}.log")
    print(f"[{name}] YADE: {' '.join(cmd)}\n        log: {log}", flush=True)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    with open(log, "w") as fh:
        fh.write(" ".join(cmd) + "\n")
        fh.flush()
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env, cwd=args.out_dir)
        try:
            rc = proc.wait(timeout=args.yade_timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            rc = f"killed after {args.yade_timeout:.0f} s"
    print(f"[{name}] YADE finished ({rc}) after {time.perf_counter() - start:.0f} s", flush=True)
    if not os.path.exists(out_json):
        sys.exit(f"[{name}] YADE wrote no result; see {log}")


def load_yade(name, out_json, digest):
    if not os.path.exists(out_json):
        sys.exit(f"[{name}] no cached YADE result {out_json}: run without --skip-yade first (needs YADE; "
                 "apt-get install -y yade)")
    with open(out_json) as fh:
        y = json.load(fh)
    if y.get("bed_digest") != digest:
        sys.exit(f"[{name}] {out_json} was computed on another bed (digest {y.get('bed_digest')} != {digest}): "
                 "the deposition changed; re-run YADE (without --skip-yade)")
    return y


# ----------------------------------------------------------------------------------------------- compacta
def run_compacta(name, bed_file, out_json, args):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in [os.path.join(ROOT, "build", "python"), os.path.join(ROOT, "py"),
                                                     env.get("PYTHONPATH", "")] if p)
    cmd = [sys.executable, "-c", WORKER, bed_file, repr(args.rho), repr(E), repr(NU), args.relaxation]
    print(f"[{name}] compacta: worker on {bed_file}, limit {args.timeout:.0f} s", flush=True)
    source = source_state()  # before the run: the worker imports compacta at its start
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    steps, start_rec, result, error, settings = [], None, None, None, {}
    status = "ok"
    stderr_lines = []

    def read_stdout():
        nonlocal start_rec, result, error
        for line in proc.stdout:
            rec = json.loads(line)
            if "settings" in rec:
                settings.update(rec["settings"])
            elif "start" in rec:
                start_rec = rec
            elif "step" in rec:
                steps.append(rec)
                print(f"[{name}]   step {rec['step']:3d} rho {rec['rho']:.4f} sigma_up {rec['sigma_up']:.3e} "
                      f"residual {rec['residual']:.1e} yade-measure {rec['yade_unbalanced']:.1e} "
                      f"wall {rec['wall']:7.1f} s", flush=True)
            elif "result" in rec:
                result = rec["result"]
            elif "error" in rec:
                error = rec["error"]

    readers = [threading.Thread(target=read_stdout, daemon=True),
               threading.Thread(target=lambda: stderr_lines.extend(proc.stderr), daemon=True)]
    for t in readers:
        t.start()
    try:
        proc.wait(timeout=args.timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        status = f"timed out after {args.timeout:.0f} s"
    proc.wait()
    for t in readers:
        t.join()
    stderr = "".join(stderr_lines)
    if status == "ok" and proc.returncode != 0:
        status = f"failed: {error or (stderr.strip().splitlines() or ['exit ' + str(proc.returncode)])[-1]}"
    out = {"engine": "compacta", "status": status, "start": start_rec, "steps": steps, "result": result,
           "elapsed": time.perf_counter() - start, "date": time.strftime("%Y-%m-%d %H:%M"),
           "settings": dict(settings, timeout=args.timeout), "source": source}
    with open(out_json, "w") as fh:
        json.dump(out, fh, indent=1)
    print(f"[{name}] compacta: {status}; {len(steps)} steps"
          + (f", rho reached {steps[-1]['rho']:.4f}" if steps else ""), flush=True)
    return out


def source_state():
    """The commit compacta was run from, and whether core/ pkg/ py/ had uncommitted changes."""
    def git(*a):
        try:
            return subprocess.run(["git", "-C", ROOT, *a], capture_output=True, text=True, timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""
    return {"commit": git("rev-parse", "--short", "HEAD"),
            "uncommitted": git("status", "--porcelain", "--", "core", "pkg", "py", "CMakeLists.txt").splitlines()}


# ----------------------------------------------------------------------------------------------- comparison
RHO_MATCH = 5e-5  # YADE stops within half a time step (< 1e-5 in rho) of a target density: the same state


def bracket(steps, rho):
    """The two consecutive compacta records whose densities bracket rho (None if not reached)."""
    for a, b in zip(steps, steps[1:]):
        if a["rho"] <= rho + RHO_MATCH and rho <= b["rho"] + RHO_MATCH:
            return a, b
    return None


def interp(a, b, rho, key):
    from compacta.stats.curves import interpolate_curve
    return interpolate_curve([a["rho"], b["rho"]], [a[key], b[key]], rho, outside="clamp", log=True)


def compare(name, y, c):
    records = ([c["start"]] if c.get("start") else []) + c["steps"]
    for r in records:
        r.setdefault("step", 0)
    rows = []
    for s in y["states"]:
        if s.get("rho_target") is None:
            continue
        row = {"rho": s["rho"], "yade": s}
        br = bracket(records, s["rho"])
        if br:
            a, b = br
            row["compacta"] = {
                "sigma_up": interp(a, b, s["rho"], "sigma_up"), "sigma_low": interp(a, b, s["rho"], "sigma_low"),
                "residual": max(a["residual"], b["residual"]),
                "yade_unbalanced": max(a["yade_unbalanced"], b["yade_unbalanced"]),
                "yade_unbalanced_max": max(a["yade_unbalanced_max"], b["yade_unbalanced_max"]),
                "wall": b["wall"], "cpu": b["cpu"], "steps": f"{a['step']}-{b['step']}",
                "jammed": bool(a.get("jammed", True) and b.get("jammed", True)),
                "exact": abs(b["rho"] - s["rho"]) < RHO_MATCH or abs(a["rho"] - s["rho"]) < RHO_MATCH}
            if abs(b["rho"] - s["rho"]) < RHO_MATCH:  # the state itself: no interpolation
                row["compacta"].update(sigma_up=b["sigma_up"], sigma_low=b["sigma_low"], residual=b["residual"],
                                       yade_unbalanced=b["yade_unbalanced"], yade_unbalanced_max=b["yade_unbalanced_max"],
                                       steps=str(b["step"]))
        rows.append(row)
    return rows


def fmt(x, f="{:.3g}"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return f.format(x)


def imbalance(up, low):
    return (up - low) / up if up else float("nan")


def markdown(name, y, c, rows):
    ys, cs = y["settings"], c["settings"]
    last = c["steps"][-1] if c["steps"] else None
    out = [f"### Bed `{name}`: N = {y['n']}, D = {y['die_diameter'] * 1e3:g} mm, R = {y['radius'] * 1e6:g} µm, "
           f"ρ at the bed top {y['rho_start']:.4f}", ""]
    out.append(f"YADE {y.get('version', '')}: punch {ys['velocity']:g} m/s ({ys['velocity_over_R_per_step']:.2e} R "
               f"per step), dt = {ys['dt']:.3e} s, damping {ys['damping']}, {ys['segments']} die facets, walls "
               f"`{ys['walls']}`; status {y['status']}, compaction to ρ = {ys['rho_final']} "
               f"{fmt(y.get('compaction_wall'), '{:.0f}')} s wall / {fmt(y.get('compaction_cpu'), '{:.0f}')} s CPU "
               f"({y['states'][-1]['iter'] if y['states'] else 0} steps; relaxation branches not included).")
    res = c.get("result") or {}
    src = c.get("source", {})
    relax = {"newton": "Newton + FIRE hand-over", "fire": "FIRE alone", "lbfgs": "L-BFGS"}.get(cs.get("relaxation"), cs.get("relaxation"))
    out.append(f"compacta (commit {src.get('commit', '?')}"
               f"{', uncommitted changes in ' + str(len(src['uncommitted'])) + ' source files' if src.get('uncommitted') else ''}): "
               f"{cs.get('law')}, CompactionSettings defaults (strain increment {cs.get('strain_increment', cs.get('strain'))}, tol {cs.get('tol', 0):g}, "
               f"{relax}, neighbours {cs.get('neighbours', 'triangulation')}; engines {', '.join(cs.get('engines', []))}); "
               f"status **{c['status']}**"
               + (f", {res['steps']} steps, {res['wall']:.0f} s wall / {res['cpu']:.0f} s CPU, peak RSS "
                  f"{res['peak_mb']:.0f} MB" if res else
                  (f", last state step {last['step']} at ρ = {last['rho']:.4f} after {last['wall']:.0f} s wall / "
                   f"{last['cpu']:.0f} s CPU" if last else "")) + f" ({c['date']}).")
    out.append("")
    out.append("| ρ | YADE σ_up [MPa] | YADE σ_low [MPa] | YADE (σ_up−σ_low)/σ_up | compacta σ_up [MPa] | "
               "compacta (σ_up−σ_low)/σ_up | σ_up compacta/YADE − 1 | compacta steps |")
    out.append("|---|---|---|---|---|---|---|---|")
    for r in rows:
        ya, co = r["yade"], r.get("compacta")
        out.append(f"| {r['rho']:.3f} | {fmt(ya['sigma_up'] / 1e6, '{:.4g}')} | {fmt(ya['sigma_low'] / 1e6, '{:.4g}')} | "
                   f"{fmt(imbalance(ya['sigma_up'], ya['sigma_low']), '{:+.1%}')} | "
                   + (f"{fmt(co['sigma_up'] / 1e6, '{:.4g}')} | "
                      f"{fmt(imbalance(co['sigma_up'], co['sigma_low']), '{:+.1e}') if co['jammed'] else '– (unjammed)'} | "
                      f"{fmt(co['sigma_up'] / ya['sigma_up'] - 1 if ya['sigma_up'] > 0 else None, '{:+.1%}')} | "
                      f"{co['steps']}{'' if co['exact'] else ' (interp.)'}{'' if co['jammed'] else ', unjammed'} |" if co else "not reached | – | – | – |"))
    out.append("")
    out.append("| ρ | YADE unbalanced (mean) | YADE max-based | YADE wall [s] | compacta ‖r‖∞/f̄ | compacta, YADE's "
               "mean measure | compacta, YADE's max measure | compacta wall [s] | compacta CPU [s] |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ya, co = r["yade"], r.get("compacta")
        out.append(f"| {r['rho']:.3f} | {fmt(ya['unbalanced'], '{:.1e}')} | {fmt(ya['unbalanced_max'], '{:.1e}')} | "
                   f"{ya['wall']:.0f} | "
                   + (f"{fmt(co['residual'], '{:.1e}')}{'' if co['jammed'] else ' (unjammed)'} | "
                      f"{fmt(co['yade_unbalanced'], '{:.1e}')} | "
                      f"{fmt(co['yade_unbalanced_max'], '{:.1e}')} | {co['wall']:.0f} | {co['cpu']:.0f} |" if co else
                      "not reached | – | – | – | – |"))
    if y.get("relaxed"):
        out.append("")
        out.append("YADE with the punch stopped at a state and the bed relaxed (on a copy, except at the last state):")
        out.append("")
        out.append("| ρ | relax to | steps | wall [s] | unbalanced reached | max-based | σ_up [MPa] | σ_low [MPa] | "
                   "σ_up change by relaxing | compacta σ_up [MPa] | compacta/YADE relaxed − 1 |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|")
        by_rho = {round(r["rho"], 6): r for r in rows}
        for rel in y["relaxed"]:
            before = next((s for s in y["states"] if s.get("rho_target") == rel["rho_target"]), None)
            row = by_rho.get(round(before["rho"], 6)) if before else None
            co = row.get("compacta") if row else None
            out.append(f"| {rel['rho']:.3f} | {ys['relax_tol']:g} | {rel['relax_steps']} | {rel['wall']:.0f} | "
                       f"{rel['unbalanced']:.1e}{'' if rel['reached_tol'] else ' (cap)'} | {rel['unbalanced_max']:.1e} | "
                       f"{rel['sigma_up'] / 1e6:.4g} | {rel['sigma_low'] / 1e6:.4g} | "
                       f"{fmt(rel['sigma_up'] / before['sigma_up'] - 1 if before and before['sigma_up'] > 0 else None, '{:+.1%}')} | "
                       + (f"{co['sigma_up'] / 1e6:.4g} | {fmt(co['sigma_up'] / rel['sigma_up'] - 1 if rel['sigma_up'] > 0 else None, '{:+.1%}')} |"
                          if co else "not reached | – |"))
    # headline: wall-time ratio
    y_final = next((s for s in y["states"] if s.get("rho_target") == ys["rho_final"]), None)
    out.append("")
    if y_final and res:
        out.append(f"Wall-time ratio to ρ = {ys['rho_final']}: YADE {y_final['wall']:.0f} s / compacta {res['wall']:.0f} s "
                   f"= **{y_final['wall'] / res['wall']:.2f}** (CPU: {y_final['cpu']:.0f} s / {res['cpu']:.0f} s = "
                   f"{y_final['cpu'] / res['cpu']:.2f}).")
    elif y_final and last:
        common = [r for r in rows if r.get("compacta")]
        if common:
            r = common[-1]
            out.append(f"compacta did not reach ρ = {ys['rho_final']} ({c['status']}, at ρ = {last['rho']:.4f}). At the "
                       f"last common state ρ = {r['rho']:.3f}: YADE {r['yade']['wall']:.0f} s, compacta "
                       f"{r['compacta']['wall']:.0f} s wall (ratio {r['yade']['wall'] / r['compacta']['wall']:.2f}).")
        else:
            out.append(f"compacta reached no YADE state ({c['status']}, at ρ = {last['rho']:.4f}).")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--beds", nargs="+", default=["2000", "6k"], choices=list(BEDS))
    ap.add_argument("--skip-yade", action="store_true", help="reuse <out-dir>/yade_<bed>.json")
    ap.add_argument("--skip-compacta", action="store_true", help="reuse <out-dir>/compacta_<bed>.json")
    ap.add_argument("--yade-only", action="store_true", help="run YADE and stop (no compacta, no report)")
    ap.add_argument("--relaxation", choices=["default", "lbfgs", "newton", "fire"], default="default",
                    help="compacta's static solver; default: CompactionSettings' default")
    ap.add_argument("--timeout", type=float, default=1200.0, help="compacta's wall-time limit per bed [s]")
    ap.add_argument("--rho", type=float, default=0.85, help="final relative density")
    ap.add_argument("--states", type=float, nargs="+", default=STATES)
    ap.add_argument("--yade-velocity", type=float, default=None,
                    help=f"punch speed [m/s]; default per bed {YADE_VELOCITY}")
    ap.add_argument("--yade-walls", choices=["matched", "native"], default="matched")
    ap.add_argument("--segments", type=int, default=96, help="die facets in YADE")
    ap.add_argument("--relax-at", type=float, nargs="*", default=[0.70, 0.85])
    ap.add_argument("--relax-tol", type=float, default=1e-4)
    ap.add_argument("--relax-seconds", type=float, default=120.0)
    ap.add_argument("--yade-timeout", type=float, default=2400.0, help="kill YADE after this wall time [s]")
    ap.add_argument("--out-dir", default=os.path.join(HERE, "out"))
    args = ap.parse_args()
    args.out_dir = os.path.abspath(args.out_dir)
    os.makedirs(args.out_dir, exist_ok=True)
    if not args.skip_yade and shutil.which("yade") is None:
        print(INSTALL_HINT, file=sys.stderr)
        return 2
    for name in args.beds:
        bed = make_bed(name)
        bed_file = os.path.join(args.out_dir, f"bed_{name}.json")
        digest = write_bed(bed, name, bed_file)
        print(f"[{name}] bed: N = {bed.n}, top {bed.top * 1e3:.4f} mm, rho {bed.relative_density():.4f}, "
              f"digest {digest[:12]} -> {bed_file}", flush=True)
        y_json = os.path.join(args.out_dir, f"yade_{name}.json")
        c_json = os.path.join(args.out_dir, f"compacta_{name}.json")
        if not args.skip_yade:
            run_yade(name, bed_file, y_json, args)
        y = load_yade(name, y_json, digest)
        if args.yade_only:
            continue
        if args.skip_compacta:
            with open(c_json) as fh:
                c = json.load(fh)
        else:
            c = run_compacta(name, bed_file, c_json, args)
        rows = compare(name, y, c)
        text = markdown(name, y, c, rows)
        with open(os.path.join(args.out_dir, f"vs_yade_{name}.md"), "w") as fh:
            fh.write(text)
        print(text, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
