"""Control against the jamming literature: frictionless Hertz spheres in a triply periodic cell, compressed
isotropically and affinely through jamming (O'Hern, Silbert, Liu & Nagel, Phys. Rev. E 68, 011306, 2003).

Per seed and mixture (monodisperse; 50:50 bidisperse, radius ratio 1.4), as scenes/periodic_jamming.py:
random centres at phi = 0.3, relaxed; bisection for phi_J (compress by dphi, go back and halve dphi when the
relaxed state is jammed, down to --dphi-min); then compression from phi_J to phi_J + --above in increments of
at most --max-increment, every state relaxed by L-BFGS at |r|_inf / f_mean <= 1e-9 and measured (virial
pressure, Z without rattlers, energy per particle, crystalline fraction of compacta.stats.structure).
Fits Z - Z_c = A dphi^a and p = B dphi^b (scipy curve_fit, 95 % intervals), writes studies/periodic_control.md
and doc/periodic_*.png.

    PYTHONPATH=build/python:py nice -n 10 /usr/bin/python3 bench/periodic_jamming.py --n 2000 --seeds 1 2 3 \\
        [--results bench/out/periodic.jsonl] [--structure /work/main/py/compacta/stats/structure.py]

--results keeps every finished run (one JSON line per mixture and seed), so a killed ensemble resumes and the
report can be rewritten without running anything (--report-only).
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import time

import numpy as np
from scipy import optimize, stats

import compacta as cp

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
E, NU = 1.0, 0.3
E_STAR = E / (2 * (1 - NU ** 2))
MIXTURES = {"monodisperse": 1.0, "bidisperse": 1.4}
LITERATURE = {"monodisperse": 0.639, "bidisperse": 0.648}  # O'Hern et al. 2003, N -> infinity


def load_structure(path):
    """compacta.stats.structure, or the file at path with its sibling lattices.py (modules of the same
    package that may not be merged into this tree yet)."""
    try:
        from compacta.stats import structure
        return structure
    except ImportError:
        if not path or not os.path.isfile(path):
            return None
        import compacta.stats
        module = None
        for name in ("lattices", "structure"):
            spec = importlib.util.spec_from_file_location(f"compacta.stats.{name}",
                                                          os.path.join(os.path.dirname(path), name + ".py"))
            module = importlib.util.module_from_spec(spec)
            sys.modules[spec.name] = module  # dataclasses and relative imports look it up there
            setattr(compacta.stats, name, module)
            spec.loader.exec_module(module)
        return module


def crystalline(structure, scene):
    if structure is None:
        return float("nan")
    s = structure.summary(scene.positions, scene.radii, box=np.array(scene.cell))
    return float(s["crystalline_fraction"])


def run_one(n, mixture, seed, args, structure, log):
    t0 = time.process_time()
    scene = cp.periodic.random_cell(n, packing_fraction=0.3, radius=0.5, ratio=MIXTURES[mixture], seed=seed,
                                    law=cp.HertzElastic(E=E, nu=NU))
    compressor = cp.periodic.Compressor(scene, relax=cp.LbfgsRelaxation(tol=args.tol))
    jam = cp.periodic.find_jamming(compressor, dphi=1e-2, dphi_min=args.dphi_min, log=log)
    phi_j = jam["phi_j"]
    bisection_cpu = time.process_time() - t0
    targets = phi_j + np.geomspace(args.first_above, args.above, args.points)
    states = []
    # the jammed state closest to phi_J, from the bisection: Z_c
    js = dict(jam["jammed_state"])
    js["crystalline"] = float("nan")
    states.append(js)
    for target in targets:
        try:
            while cp.periodic.packing_fraction_of(scene) < target - 1e-12:
                step = min(target, cp.periodic.packing_fraction_of(scene) + args.max_increment)
                state = compressor.to(step)
        except cp.ConvergenceError as stall:  # at the round-off floor near phi_J: skip this target
            log(f"  target {target:.6f}: {stall}")
            compressor.restore(compressor.save())  # the solver's last positions; rebuild the lists
            continue
        # the crystalline fraction at jamming (the first target) and at the end of the compression
        state["crystalline"] = crystalline(structure, scene) if target in (targets[0], targets[-1]) else float("nan")
        states.append(state)
        log(f"  phi {state['phi']:.6f} dphi {state['phi'] - phi_j:.2e} p/E* {state['pressure'] / E_STAR:.3e} "
            f"Z {state['z']:.3f} ratt {state['rattler_fraction']:.3f} iters {state['iterations']}")
    return {"mixture": mixture, "seed": seed, "n": n, "phi_j": phi_j, "phi_unjammed": jam["phi_unjammed"],
            "phi_jammed": jam["phi_jammed"], "bisection_steps": len(jam["history"]), "states": states,
            "floor": jam["floor"],
            "bisection_cpu_seconds": bisection_cpu, "cpu_seconds": time.process_time() - t0,
            "crystalline_top": states[-1]["crystalline"], "crystalline_jamming": states[1]["crystalline"]}


def fit(f, x, y, p0, relative=False):
    """Least squares of y = f(x, *p) (relative residuals with relative=True, so every decade weighs alike);
    the parameters with their 95 % half-intervals (Student t on curve_fit's covariance)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    p, cov = optimize.curve_fit(f, x, y, p0=p0, sigma=y if relative else None, maxfev=20000)
    t = stats.t.ppf(0.975, len(x) - len(p))
    return [(float(v), float(t * e)) for v, e in zip(p, np.sqrt(np.diag(cov)))]


def onset_fit(phi, p):
    """p = B (phi - phi_0)^b with phi_0 free: the jamming point the pressure extrapolates to."""
    phi, p = np.asarray(phi), np.asarray(p)
    return fit(lambda x, B, x0, b: B * np.clip(x - x0, 1e-12, None) ** b, phi, p,
               [p[-1] / 0.05 ** 1.5, phi[0] - 1e-3, 1.5], relative=True)


def jammed_states(run):
    """The states above the bisection's last unjammed one (the first is its closest jammed state)."""
    return [s for s in run["states"] if s["jammed"]]


def report(runs, args):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    lines = ["# Control: jamming of frictionless Hertz spheres in a periodic cell", "",
             "Frictionless Hertz spheres (E = 1, ν = 0.3; pressures over E* = E/(2(1 − ν²))) in a triply "
             "periodic cube, compressed isotropically and affinely by `IsotropicCompression`, every state relaxed "
             f"by L-BFGS to |r|∞/f̄ ≤ {args.tol:g} (the die runs' criterion), against O'Hern, Silbert, Liu & "
             "Nagel, Phys. Rev. E 68, 011306 (2003).", "",
             f"Command (code of commit {commit}; one process per mixture):", "",
             "    PYTHONPATH=build/python:py nice -n 10 /usr/bin/python3 bench/periodic_jamming.py "
             f"--n {args.n} --seeds {' '.join(map(str, args.seeds))} --mixtures MIXTURE --dphi-min {args.dphi_min:g} "
             f"--first-above {args.first_above:g} --above {args.above:g} --points {args.points} "
             f"--max-increment {args.max_increment:g} --results RESULTS.jsonl", "",
             "## Protocol", "",
             f"- N = {args.n} spheres: monodisperse (diameter 1), or 50:50 bidisperse with diameters 1 and 1.4.",
             "- Random centres at φ = 0.3 (uniform in the cube), the overlaps relaxed by the same solver.",
             "- Bisection along compaction (O'Hern's protocol): compress affinely by Δφ (first 1e-2) and relax; "
             "when the relaxed state is jammed, return to the last unjammed state and halve Δφ, until "
             f"Δφ < {args.dphi_min:g}. φ_J(bisection) is the midpoint of the last unjammed and the closest jammed "
             "state.",
             "- Jammed: the solver ended in force balance (|r|∞/f̄ ≤ 1e-9) with force-carrying contacts "
             "(γ/(R_i+R_j) > 1e-9). Unjammed: every overlap relaxed below 1e-9 (R_i + R_j). In O'Hern's energy "
             "unit for Hertz, ε = (4/3) E* R̄^{1/2} σ^{5/2}, an unjammed state then has E/N below about 1e-22 ε, "
             "far under O'Hern's floor of 1e-16 ε, and a jammed one E/N of order ε Δφ^{5/2}: the two are never "
             "confused, and the floor itself corresponds to Δφ of order 1e-6.",
             f"- The bisection here stops at Δφ < {args.dphi_min:g}, not at O'Hern's ~1e-6, for cost: a relaxation "
             "near φ_J takes 1e4–1e5 L-BFGS iterations (critical slowing down), and the machine is shared. "
             "The scaling fits use Δφ = φ − φ_J(bisection) of each seed and only states with "
             f"Δφ ≥ {args.fit_from:g}, where the bracket's half-width is a small part of Δφ. As a cross-check, "
             "p = B (φ − φ_0)^b is also fitted with φ_0, B and b all free to each seed's jammed states.",
             f"- Above the bracket: compression to φ_J(bisection) + Δφ, Δφ = {args.first_above:g} … "
             f"{args.above:g} ({args.points} geometric points), in increments of at most {args.max_increment:g} "
             "in φ, each state relaxed from the last and measured (virial pressure, energy, Z).",
             "- Z: pair contacts with positive overlap among the particles left after removing rattlers (fewer "
             "than 4 contacts) again and again (`compacta.periodic.coordination`).",
             "- Crystalline fraction: `compacta.stats.structure.summary(positions, radii, box=cell)` (ten Wolde "
             "solid bonds d6 > 0.7, at least 7 of them, neighbours within 1.2 (R_i + R_j), Lechner–Dellago "
             "averages), at the first state above the bracket and at the end of the compression.", ""]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    lines += ["## Per seed", "",
              "| mixture | seed | φ_J bisection [unjammed, jammed] | φ_0 of a free fit of p (95 %) | its b | Z at "
              "the closest jammed state | its φ − φ_J | rattlers there | crystalline at jamming / at φ_end | "
              "φ_end | CPU s |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    summary = {}
    colours = {"monodisperse": "C0", "bidisperse": "C3"}
    for mixture in MIXTURES:
        rs = sorted([r for r in runs if r["mixture"] == mixture], key=lambda r: r["seed"])
        if not rs:
            continue
        d_all, z_all, p_all = [], [], []
        phi0s, zcs = [], []
        for r in rs:
            st = jammed_states(r)
            phi = np.array([s["phi"] for s in st])
            pr = np.array([s["pressure"] / E_STAR for s in st])
            z = np.array([s["z"] for s in st])
            B, phi0, b = onset_fit(phi, pr)
            phi0s.append(phi0[0])
            zcs.append(z[0])
            d = phi - r["phi_j"]
            d_all += list(d)
            z_all += list(z)
            p_all += list(pr)
            lines.append(f"| {mixture} | {r['seed']} | {r['phi_j']:.4f} [{r['phi_unjammed']:.4f}, "
                         f"{r['phi_jammed']:.4f}] | {phi0[0]:.4f} ± {phi0[1]:.4f} | {b[0]:.2f} ± {b[1]:.2f} | "
                         f"{z[0]:.3f} | {d[0]:.1e} | {st[0]['rattler_fraction']:.3f} | "
                         f"{r['crystalline_jamming']:.3f} / {r['crystalline_top']:.3f} | {st[-1]['phi']:.4f} | "
                         f"{r['cpu_seconds']:.0f} |")
            label = f"{mixture}" if r is rs[0] else None
            axes[0].loglog(d, pr, "o-", ms=3, color=colours[mixture], alpha=0.7, label=label)
            axes[1].loglog(d, z - 6, "o-", ms=3, color=colours[mixture], alpha=0.7, label=label)
            axes[2].plot(phi, pr ** (2 / 3), "o", ms=3, color=colours[mixture], alpha=0.7, label=label)
        d_all, z_all, p_all = map(np.array, (d_all, z_all, p_all))
        ok = d_all >= args.fit_from
        low = ok & (d_all <= args.fit_to)
        summary[mixture] = dict(
            phi_j=[r["phi_j"] for r in rs], phi0=phi0s, zc=zcs,
            p=fit(lambda x, B, b: B * x ** b, d_all[ok], p_all[ok], [1.0, 1.5], relative=True),
            z=fit(lambda x, c, A, a: c + A * x ** a, d_all[ok], z_all[ok], [6.0, 5.0, 0.5]),
            z6=fit(lambda x, A, a: A * x ** a, d_all[ok], z_all[ok] - 6.0, [5.0, 0.5], relative=True),
            p_low=fit(lambda x, B, b: B * x ** b, d_all[low], p_all[low], [1.0, 1.5], relative=True),
            z6_low=fit(lambda x, A, a: A * x ** a, d_all[low], z_all[low] - 6.0, [5.0, 0.5], relative=True),
            crystal_j=[r["crystalline_jamming"] for r in rs], crystal=[r["crystalline_top"] for r in rs],
            phi_end=[r["states"][-1]["phi"] for r in rs], n_states=int(ok.sum()))

    def mean_sd(v, digits=4):
        v = np.asarray(v, float)
        sd = v.std(ddof=1) if len(v) > 1 else float("nan")
        return f"{v.mean():.{digits}f} ± {sd:.{digits}f} (sd, {len(v)} seeds)"

    def iv(pair, digits=3):
        return f"{pair[0]:.{digits}f} ± {pair[1]:.{digits}f}"

    def row(name, fmt, literature):
        cells = [fmt(summary[m]) if m in summary else "—" for m in MIXTURES]
        return f"| {name} | {cells[0]} | {cells[1]} | {literature} |"

    lines += ["", "## Against the literature", "",
              "| quantity | monodisperse | bidisperse 1:1.4 | O'Hern et al. 2003 |", "|---|---|---|---|",
              row("φ_J, bisection midpoint", lambda s: mean_sd(s["phi_j"]),
                  "0.639 ± 0.001 mono (N → ∞), 0.648 bidisperse"),
              row("φ_0 of p = B (φ − φ_0)^b, all free (cross-check)", lambda s: mean_sd(s["phi0"]), "—"),
              row("Z at the closest jammed state, no rattlers", lambda s: mean_sd(s["zc"], 3), "Z_c = 6"),
              row("Z = Z_c + A Δφ^a: Z_c", lambda s: iv(s["z"][0]), "6"),
              row("… exponent a", lambda s: iv(s["z"][2]), "0.5"),
              row("Z − 6 = A Δφ^a: a", lambda s: iv(s["z6"][1]), "0.5"),
              row("p/E* = B Δφ^b: b", lambda s: iv(s["p"][1]), "3/2 (α − 1, α = 5/2)"),
              row(f"… b over Δφ ≤ {args.fit_to:g}", lambda s: iv(s["p_low"][1]), "3/2"),
              row(f"Z − 6 = A Δφ^a over Δφ ≤ {args.fit_to:g}: a", lambda s: iv(s["z6_low"][1]), "0.5"),
              row("crystalline fraction at jamming", lambda s: mean_sd(s["crystal_j"], 3), "—"),
              row("crystalline fraction at φ_end", lambda s: mean_sd(s["crystal"], 3), "—"),
              row("φ_end", lambda s: mean_sd(s["phi_end"], 4), "—"),
              "",
              f"Pooled fits over the seeds' jammed states with Δφ = φ − φ_J(bisection) ≥ {args.fit_from:g}; "
              "intervals 95 % (Student t on curve_fit's covariance; they ignore the uncertainty of φ_J). "
              + ", ".join(f"{m}: {summary[m]['n_states']} states" for m in summary) + ".", ""]
    axes[0].set(xlabel="φ − φ_J", ylabel="p / E*", title="virial pressure")
    axes[1].set(xlabel="φ − φ_J", ylabel="Z − 6", title="excess coordination (rattlers removed)")
    axes[2].set(xlabel="φ", ylabel="(p / E*)^(2/3)", title="p^(2/3) vanishes linearly at φ_J")
    xs = np.geomspace(1e-3, 0.08, 10)
    axes[0].loglog(xs, 0.3 * xs ** 1.5, "k--", label="∝ Δφ^1.5")
    axes[1].loglog(xs, 8 * xs ** 0.5, "k--", label="∝ Δφ^0.5")
    for a in axes:
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(os.path.dirname(os.path.abspath(args.out)), "periodic_jamming.png"), dpi=110)
    lines += ["![pressure and coordination against φ − φ_J](periodic_jamming.png)", ""]
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--mixtures", nargs="+", default=list(MIXTURES), choices=list(MIXTURES))
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--dphi-min", type=float, default=1e-6)
    ap.add_argument("--first-above", type=float, default=1e-5)
    ap.add_argument("--above", type=float, default=0.06)
    ap.add_argument("--points", type=int, default=12)
    ap.add_argument("--max-increment", type=float, default=2e-3)
    ap.add_argument("--fit-from", type=float, default=3e-3, help="smallest phi - phi_J in the scaling fits")
    ap.add_argument("--fit-to", type=float, default=2e-2, help="largest phi - phi_J of the low-range fits")
    ap.add_argument("--results", default=os.path.join(HERE, "out", "periodic.jsonl"))
    ap.add_argument("--structure", default="/work/main/py/compacta/stats/structure.py")
    ap.add_argument("--out", default=os.path.join(ROOT, "studies", "periodic_control.md"))
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()
    os.makedirs(os.path.dirname(os.path.abspath(args.results)), exist_ok=True)
    runs = []
    if os.path.isfile(args.results):
        with open(args.results) as f:
            runs = [json.loads(line) for line in f if line.strip()]
    structure = load_structure(args.structure)
    log = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
    if not args.report_only:
        for mixture in args.mixtures:
            for seed in args.seeds:
                if any(r["mixture"] == mixture and r["seed"] == seed and r["n"] == args.n for r in runs):
                    continue
                log(f"{mixture} seed {seed}")
                r = run_one(args.n, mixture, seed, args, structure, log)
                runs.append(r)
                with open(args.results, "a") as f:
                    f.write(json.dumps(r) + "\n")
    report([r for r in runs if r["n"] == args.n], args)


if __name__ == "__main__":
    main()
