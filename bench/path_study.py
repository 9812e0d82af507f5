"""Is the compaction path physical? The quasi-static limit of compacta's die compaction.

Two studies, each resumable (finished runs are kept in a JSON-lines file and skipped when the script is run
again), whose results studies/physics_validation.md reports.

ensemble: compactions of one bed preset deposited with several seeds, over punch increments and static
    solvers. Every step's density, punch stress and bulk coordination is kept, and the sphere centres at the
    first state at or past each --checkpoints density (plus the state before it), for the structure statistics
    (compacta.stats.structure) at those densities.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/path_study.py ensemble --bed 6k --seeds 1 2 3 4 \\
        --m 1 --strains 1.6e-2 4e-3 --solvers lbfgs --rho-max 0.85 --results bench/out/path_6k.jsonl

same-state: from states along a compaction of a small bed, one punch increment solved by every solver and by
    the gradient-flow reference (compacta.GradientFlowRelaxation: overdamped steepest descent, the definition
    of the quasi-static path), compared particle by particle.

    PYTHONPATH=build/python:py /usr/bin/python3 bench/path_study.py same-state --n 1000 --diameter 5.4e-3 \\
        --m 1 --strain 1.6e-2 --results bench/out/same_state_1k.jsonl

report: the tables of both studies (markdown on stdout, figures into --figures): ensemble-report (per setting,
    mean and standard error over the seeds), cost-report (where each run's iterations go around its onset),
    size-report (the iterations within a band of the onset, per bed and m: how they grow with the bed),
    resample-fits (the fits of a fine path's curves at the densities the jamming schedule would have
    visited: whether two paths differ in the curve or only in its sampling).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

import compacta as cp
from compacta import compaction
from compacta.stats import coordination as coord
from compacta.stats import jamming, structure
from compacta.stats.curves import interpolate_curve
from compacta.stats.lsq import FitError

EPS_TOL = 5e-5       # SPEC 5: non-zero contact
GAP_IN_RADII = 4.0   # SPEC 5: bulk


def cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def solver_engine(name: str, tol: float):
    """The static solvers compared: the three of compacta compact, L-BFGS with a short step cap or another force
    threshold, and the gradient-flow reference followed by an L-BFGS finish (GradientFlowRelaxation ends at
    `flow_tol`)."""
    if name == "lbfgs":
        return [cp.LbfgsRelaxation(tol=tol, label="relax")]
    if name == "lbfgs_cap005":
        return [cp.LbfgsRelaxation(tol=tol, max_step=0.005, label="relax")]
    if name.startswith("lbfgs_thr"):
        # lbfgs_thrX: L-BFGS counting only contacts with gamma/(2R) > X as force-carrying (default 1e-9); below
        # that a state with no such contact is an unjammed equilibrium. X = 5e-05 is SPEC 5's eps_tol.
        return [cp.LbfgsRelaxation(tol=tol, force_threshold=float(name[len("lbfgs_thr"):]), label="relax")]
    if name == "fire":
        return [cp.FireRelaxation(tol=tol, label="relax")]
    if name == "newton":
        return [cp.NewtonRelaxation(tol=tol, max_iterations=3000, label="relax")]
    if name.startswith("flow"):
        # flow: gradient flow to 1e-4, then L-BFGS from there; flow5: to 1e-5 (the reference's own check).
        flow_tol = {"flow": 1e-4, "flow5": 1e-5, "flow3": 1e-3}[name]
        return [cp.GradientFlowRelaxation(tol=flow_tol, force_threshold=1e-7, label="flow"),
                cp.LbfgsRelaxation(tol=tol, max_step=0.005, label="relax")]
    raise ValueError(f"unknown solver {name!r}")


def state_measures(scene, radius):
    """rho, sigma_up and the bulk coordination (SPEC 5) of the scene's current equilibrium; `radius` the
    mean radius (the unit of the bulk gap)."""
    m = scene.measure()
    pos = scene.positions
    walls = {w["name"]: w for w in scene.walls}
    lower = walls["lower_punch"]["point"][2]
    upper = walls["upper_punch"]["point"][2]
    c = coord.coordination(pos, scene.radii, scene.pair_contacts(), scene.wall_contacts(), walls["die"]["radius"],
                           lower, upper, EPS_TOL, GAP_IN_RADII * radius)
    return {"rho": m["density"], "sigma": m["sigma_upper"], "Z": c.z, "Z_nr": c.z_non_rattlers,
            "lower": lower, "upper": upper}


def deposition_spread(variant):
    """The radius spread (standard deviation / mean) a variant deposits with: S for "depS" (uniform radii,
    compacta.packing.deposit), 0 for the others."""
    if variant.startswith("dep"):
        try:
            return float(variant[3:])
        except ValueError:
            raise ValueError(f"variant {variant!r}: depS takes a spread S, e.g. dep0.03") from None
    return 0.0


def variant_radii(bed, variant):
    """Sphere radii of a variant: "mono", "double" and "depS" keep the bed's (depS: deposited polydisperse);
    "polyS" shrinks each sphere in place to R (1 - S u), u uniform in [0, 1] (seeded by the bed): a
    polydisperse bed with the deposited monodisperse topology and no overlaps. Its standard deviation over
    mean is S / (sqrt(12) (1 - S/2)): 0.0304 for S = 0.1, 0.0536 for S = 0.17."""
    if variant.startswith("poly"):
        spread = float(variant[4:])
        u = np.random.default_rng(1000 + (bed.seed or 0)).uniform(0.0, 1.0, bed.n)
        return bed.radius * (1.0 - spread * u)
    if variant in ("mono", "double") or variant.startswith(("dep", "unload")):
        return np.array(bed.radii)
    raise ValueError(f"unknown variant {variant!r}: mono, double (double-ended punching), polyS, depS or unloadX")


def variant_law(m, variant):
    """Storakers (kappa = 245 GPa); variant "unloadX": with elastic unloading at E = X kappa, nu = 0.3 (only
    E / kappa shapes the path)."""
    if variant.startswith("unload"):
        ratio = float(variant[len("unload"):])
        return cp.StorakersPlastic(kappa=245e9, m=m, unloading=cp.ElasticUnloading(E=ratio * 245e9, nu=0.3))
    return cp.StorakersPlastic(kappa=245e9, m=m)


def variant_scene(bed, m, settings, variant):
    """The reference engine list of compacta compact (punch, collider) on the variant's bed."""
    law = variant_law(m, variant)
    settings.double_ended = variant == "double"
    if not variant.startswith("poly"):
        return compaction.build_scene(bed, law, settings)
    empty = cp.Bed(np.zeros((0, 3)), bed.radius, bed.die_diameter, seed=bed.seed, method=bed.method)
    scene = cp.Scene.die(empty, law, upper_punch_z=bed.top)
    scene.add_spheres(bed.positions, variant_radii(bed, variant))
    scene.engines = [compaction.punch_engine(settings), compaction.collider_engine(settings)]
    return scene


def run_ensemble_one(bed, m, strain, solver, tol, rho_max, checkpoints, npz_path, variant="mono", schedule=None):
    """One compaction; returns its per-step curve and cost, and writes the checkpoint states to npz_path.
    schedule: CompactionSettings fields of the punch's jamming schedule and unjammed test (jamming_increment,
    jamming_span, jamming_ramp, jamming_restart, jamming_from, unjammed_fraction); None: no schedule, and
    CompactionSettings' unjammed test."""
    settings = compaction.CompactionSettings(strain_increment=strain, rho_max=rho_max, tol=tol,
                                             **(schedule or {"jamming_increment": 0.0}))
    scene = variant_scene(bed, m, settings, variant)
    scene.engines = scene.engines[:2] + solver_engine(solver, tol)
    curve = {k: [] for k in ("rho", "sigma", "Z", "Z_nr", "iterations", "jammed")}
    saved, previous, pending = {}, None, sorted(checkpoints)
    start_cpu, start = cpu_seconds(), time.perf_counter()
    status, message = "ok", ""
    try:
        for _ in compaction.punch_steps(scene):
            s = state_measures(scene, bed.radius)
            for k in ("rho", "sigma", "Z", "Z_nr"):
                curve[k].append(s[k])
            curve["iterations"].append(scene.relaxation["iterations"])
            curve["jammed"].append(bool(scene.relaxation["jammed"]))
            state = (scene.positions.copy(), s["rho"], s["lower"], s["upper"])
            while pending and s["rho"] >= pending[0] - 1e-9:
                target = pending.pop(0)
                saved[f"at_{target:g}"] = state
                if previous is not None:
                    saved[f"before_{target:g}"] = previous
            previous = state
    except cp.ConvergenceError as err:
        status, message = "failed", str(err)
    arrays = {"radii": scene.radii}
    for key, (pos, rho, lower, upper) in saved.items():
        arrays[key + "_positions"] = pos
        arrays[key + "_state"] = np.array([rho, lower, upper])
    np.savez_compressed(npz_path, **arrays)
    cost = {"cpu": cpu_seconds() - start_cpu, "wall": time.perf_counter() - start,
            "steps": len(curve["rho"]), "iterations": int(np.sum(curve["iterations"])), "status": status,
            "message": message}
    return cost, curve


class Results:
    """Finished runs in a JSON-lines file, keyed by their parameters."""

    def __init__(self, path):
        self.path, self.entries = path, {}
        if os.path.exists(path):
            with open(path) as fh:
                for number, line in enumerate(fh, 1):
                    try:
                        entry = json.loads(line)
                        self.entries[tuple(entry["key"])] = entry
                    except (ValueError, KeyError, TypeError) as err:
                        raise SystemExit(f"{path}:{number}: not a result line of path_study.py ({err})")

    def add(self, key, entry):
        entry["key"] = list(key)
        self.entries[tuple(key)] = entry
        with open(self.path, "a") as fh:
            fh.write(json.dumps(entry) + "\n")


DEFAULTS = compaction.CompactionSettings()


def schedule_of(args):
    """The CompactionSettings fields of an ensemble's schedule and unjammed test."""
    return {"jamming_increment": args.jamming_increment, "jamming_span": args.jamming_span,
            "jamming_ramp": args.jamming_ramp, "jamming_restart": args.jamming_restart,
            "jamming_from": args.jamming_from, "unjammed_fraction": args.unjammed_fraction}


def ensemble(args):
    os.makedirs(os.path.dirname(os.path.abspath(args.results)), exist_ok=True)
    store = Results(args.results)
    states_dir = os.path.splitext(args.results)[0] + "_states"
    os.makedirs(states_dir, exist_ok=True)
    # The order of the loops is the order of priority: every seed of a setting before the next setting.
    for m in args.m:
        for solver in args.solvers:
            for strain in args.strains:
                rho_max = args.rho_max
                if args.small_below and strain < args.small_below:
                    rho_max = args.small_rho_max
                for seed in args.seeds:
                    key = (args.bed, seed, float(m), solver, float(strain), float(args.tol), float(rho_max))
                    variant = args.variant
                    if args.jamming_increment > 0:
                        variant += f"+jam{args.jamming_increment:g}/{args.jamming_span:g}"
                        if args.jamming_from > 0:
                            variant += f"/from{args.jamming_from:g}"
                        ramp = (args.jamming_ramp, args.jamming_restart)
                        if ramp != (DEFAULTS.jamming_ramp, DEFAULTS.jamming_restart):
                            variant += f"/ramp{args.jamming_ramp:g}{'' if args.jamming_restart else '-norestart'}"
                    if args.unjammed_fraction != DEFAULTS.unjammed_fraction:
                        variant += f"+unjammed{args.unjammed_fraction:g}"
                    if variant != "mono":
                        key += (variant,)
                    if key in store.entries:
                        continue
                    bed = cp.presets.bed_from_spec(args.bed, seed=seed,
                                                   radius_spread=deposition_spread(args.variant))
                    npz = os.path.join(states_dir, f"{args.bed}_s{seed}_m{m:g}_{solver}_e{strain:g}_r{rho_max:g}"
                                                   f"{'' if variant == 'mono' else '_' + variant.replace('/', '_')}.npz")
                    print(f"run {key}", flush=True)
                    cost, curve = run_ensemble_one(bed, m, strain, solver, args.tol, rho_max, args.checkpoints, npz,
                                                   args.variant,
                                                   schedule_of(args))
                    print(f"  {cost['status']} {cost['cpu']:.1f} s CPU, {cost['steps']} steps, "
                          f"{cost['iterations']} iterations {cost['message']}", flush=True)
                    store.add(key, {"cost": cost, "curve": curve, "states": os.path.relpath(npz, states_dir),
                                    "radius": bed.radius, "die_radius": bed.die_diameter / 2, "n": bed.n})


def restored_scene(bed, law, positions, upper, strain, engines):
    """A die scene at a recorded equilibrium, whose next step is one punch increment solved by `engines`."""
    state = cp.Bed(positions, bed.radius, bed.die_diameter, seed=bed.seed, method=bed.method)
    scene = cp.Scene.die(state, law, upper_punch_z=upper)
    scene.engines = ([cp.PunchController(strain_increment=strain, until=cp.density(1.9), label="punch"),
                      cp.NeighbourCollider(search="grid", label="collider")] + engines)
    return scene


def compare(positions, reference, active, radius):
    """Largest and rms displacement between two solutions [R], over the particles `active` in the reference
    (rattlers carry no force: any position in their cage is an equilibrium, so they are left out), after the
    rotation about the die axis that brings them closest (a free rigid motion of a frictionless bed)."""
    a, b = positions[active], reference[active]
    angle = np.arctan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    c, s = np.cos(angle), np.sin(angle)
    a = np.column_stack([c * a[:, 0] - s * a[:, 1], s * a[:, 0] + c * a[:, 1], a[:, 2]])
    d = np.linalg.norm(a - b, axis=1) / radius
    return float(d.max()) if d.size else 0.0, float(np.sqrt(np.mean(d**2))) if d.size else 0.0


def same_state(args):
    store = Results(args.results)
    bed = cp.presets.bed_from_spec(f"{args.n}:{args.diameter:g}", seed=args.seed)
    law = cp.StorakersPlastic(kappa=245e9, m=args.m)
    base_npz = os.path.splitext(args.results)[0] + f"_base_m{args.m:g}_e{args.strain:g}_s{args.seed}.npz"
    if not os.path.exists(base_npz):
        run_ensemble_one(bed, args.m, args.strain, "lbfgs", args.tol, max(args.checkpoints) + 0.01,
                         args.checkpoints, base_npz)
    states = np.load(base_npz)
    for target in args.checkpoints:
        if f"at_{target:g}_positions" not in states:
            continue
        positions = states[f"at_{target:g}_positions"]
        rho, lower, upper = states[f"at_{target:g}_state"]
        solutions = {}
        for solver in ["flow"] + [s for s in args.solvers if s != "flow"]:
            key = ("same-state", args.n, args.diameter, args.seed, float(args.m), float(args.strain), float(target),
                   solver, float(args.tol))
            npz = solution_path(args.results, key)
            if key not in store.entries:
                scene = restored_scene(bed, law, positions, upper, args.strain, solver_engine(solver, args.tol))
                c0 = cpu_seconds()
                status, message = "ok", ""
                try:
                    scene.advance()
                except cp.ConvergenceError as err:
                    status, message = "failed", str(err)
                cpu = cpu_seconds() - c0
                s = state_measures(scene, bed.radius) if status == "ok" else {}
                pairs = scene.pair_contacts()
                nz = coord.nonzero_pairs(pairs, np.full(bed.n, bed.radius), EPS_TOL)
                walls = scene.wall_contacts()
                wz = coord.nonzero_walls(walls, np.full(bed.n, bed.radius), EPS_TOL)
                active, _ = coord.non_rattlers(bed.n, pairs["i"][nz], pairs["j"][nz], walls["particle"][wz])
                np.savez_compressed(npz, positions=scene.positions, active=active)
                store.add(key, {"status": status, "message": message, "cpu": cpu, "rho_start": float(rho),
                                "radius": bed.radius,
                                "measures": s, "iterations": scene.relaxation["iterations"],
                                "n_active": int(active.sum())})
                print(key, status, f"{cpu:.1f} s", message, flush=True)
            if store.entries[key]["status"] == "ok":
                solutions[solver] = np.load(npz)
    print(same_state_table(compare_same_state(args.results)))


def solution_path(results, key):
    return os.path.splitext(results)[0] + "_sol_" + "_".join(map(str, key[1:])) + ".npz"


SAME_MINIMUM = 1e-3  # [R] largest displacement between two solutions that still counts as the same minimum


def compare_same_state(results):
    """Every stored solve against the gradient-flow solve from the same state, as table rows."""
    store = Results(results)
    rows = []
    for key, entry in sorted(store.entries.items(), key=lambda kv: (kv[0][4], kv[0][5], kv[0][6], kv[0][7])):
        if key[0] != "same-state" or entry["status"] != "ok":
            continue
        ref_key = key[:7] + ("flow",) + key[8:]
        ref = store.entries.get(ref_key)
        if ref is None or ref["status"] != "ok":
            continue
        sol, refsol = np.load(solution_path(results, key)), np.load(solution_path(results, ref_key))
        radius = entry.get("radius", 220e-6)
        max_dev, rms_dev = compare(sol["positions"], refsol["positions"], refsol["active"], radius)
        rows.append({"m": key[4], "strain": key[5], "rho": key[6], "solver": key[7], "max_dev": max_dev,
                     "rms_dev": rms_dev, "same": max_dev < SAME_MINIMUM, "cpu": entry["cpu"],
                     "dsigma": entry["measures"]["sigma"] / ref["measures"]["sigma"] - 1,
                     "dZ": entry["measures"]["Z"] - ref["measures"]["Z"]})
    return rows


def same_state_table(rows):
    lines = ["| m | increment | ρ | solver | max Δx [R] | rms Δx [R] | same minimum | Δσ_up/σ_up | ΔZ "
             "| CPU [s] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['m']:g} | {r['strain']:g} | {r['rho']:.2f} | {r['solver']} | {r['max_dev']:.1e} | "
                     f"{r['rms_dev']:.1e} | {'yes' if r['same'] else 'no'} | {r['dsigma']:+.2%} | {r['dZ']:+.3f} | "
                     f"{r['cpu']:.1f} |")
    return "\n".join(lines)


STRUCTURE_KEYS = ("crystalline_fraction_bulk", "crystalline_fraction_wall", "layered_bond_fraction", "q6bar_mean")


def structure_at(positions, radii, die_radius, lower, upper):
    """The structure statistics of one die state, with the non-zero contacts (SPEC 5) found from the centres."""
    pairs = cKDTree(positions).query_pairs(2 * radii.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    reach = radii[i] + radii[j]
    nonzero = reach - np.linalg.norm(positions[i] - positions[j], axis=1) > EPS_TOL * reach
    out = structure.summary(positions, radii, walls={"die_radius": die_radius, "lower_z": lower, "upper_z": upper},
                            contacts=(i[nonzero], j[nonzero]))
    return {k: float(out[k]) for k in STRUCTURE_KEYS}


def run_structure(entry, states_dir, cache):
    """Structure statistics at each checkpoint density, interpolated linearly in rho between the state before
    and the state at (or past) it; cached by the states file."""
    name = entry["states"]
    if name in cache:
        return cache[name]
    states = np.load(os.path.join(states_dir, name))
    out = {}
    for key in states.files:
        if not key.startswith("at_") or not key.endswith("_positions"):
            continue
        target = float(key[3:-len("_positions")])
        values = []
        for prefix in ("before", "at"):
            k = f"{prefix}_{target:g}"
            if k + "_positions" not in states.files:
                continue
            rho, lower, upper = states[k + "_state"]
            radii = states["radii"] if "radii" in states.files else np.full(entry["n"], entry["radius"])
            values.append((rho, structure_at(states[k + "_positions"], radii, entry["die_radius"], lower, upper)))
        if len(values) == 2 and values[1][0] > values[0][0]:
            (r0, a), (r1, b) = values
            w = (target - r0) / (r1 - r0)
            out[f"{target:g}"] = {k: (1 - w) * a[k] + w * b[k] for k in STRUCTURE_KEYS}
        else:
            out[f"{target:g}"] = values[-1][1]
    cache[name] = out
    return out


def jamming_onset(curve):
    """The density of the first state after the last unjammed one: where the bed starts to carry load for
    good (a state jammed for a while below it, then unjammed again, does not count). Resolved to one
    increment."""
    jammed = np.asarray(curve["jammed"], bool) if curve.get("jammed") else np.asarray(curve["sigma"], float) > 0
    unjammed = np.nonzero(~jammed)[0]
    if unjammed.size == jammed.size:
        return np.nan
    return float(curve["rho"][unjammed[-1] + 1]) if unjammed.size else float(curve["rho"][0])


def curve_fits(curve, fit_rho_max=None):
    """rho_c and theta of the jamming fit, beta of the pressure fit at that rho_c (compacta.stats.jamming), over
    the loaded states (jammed, when recorded; else a positive punch stress) up to fit_rho_max (None: all), and
    the jamming onset. Runs to different densities compare only over the same fit range: the fits' rho_c and
    beta move with it (the power laws describe the curve only approximately)."""
    rho, sigma, z = (np.asarray(curve[k], float) for k in ("rho", "sigma", "Z"))
    loaded = np.asarray(curve["jammed"], bool) if curve.get("jammed") else sigma > 0
    loaded &= np.isfinite(z) & (z > 0)
    if fit_rho_max is not None:
        loaded &= rho <= fit_rho_max + 1e-9
    out = {"onset": jamming_onset(curve)}
    if not loaded.any():
        return out
    below = ~loaded & (rho < rho[loaded].min())
    floor = float(rho[below].max()) if below.any() else None
    try:
        jam = jamming.fit_jamming(rho[loaded], z[loaded], rho_floor=floor)
        rho_c = jam.value("rho_c")
        press = jamming.fit_pressure(rho[loaded], sigma[loaded], rho_c)
        out.update({"rho_c": rho_c, "theta": jam.value("theta"), "beta": press.value("beta")})
    except FitError:
        pass
    return out


ONSET_BAND = 0.005  # the unjammed states this close below the onset: where a fine path's iterations go


def iteration_shares(curve, span=0.03):
    """Where a run's relaxation iterations go, relative to its jamming onset: shares before the onset (and of
    those, in the unjammed states within ONSET_BAND below it), within `span` above it, and after; and its
    costliest step."""
    rho, it = np.asarray(curve["rho"], float), np.asarray(curve["iterations"], float)
    jammed = np.asarray(curve["jammed"], bool)
    onset = jamming_onset(curve)
    total = it.sum()
    before = rho < onset - 1e-12
    band = before & ~jammed & (rho > onset - ONSET_BAND)
    within = ~before & (rho < onset + span)
    return {"onset": onset, "iterations": int(total), "before": it[before].sum() / total,
            "band": it[band].sum() / total, "band_steps": int(band.sum()), "span": it[within].sum() / total,
            "after": it[~before & ~within].sum() / total, "worst": int(it.max()),
            "worst_rho": float(rho[int(np.argmax(it))])}


def finished_jammed_runs(paths):
    """(key, entry) of every run in the result files that finished and recorded its jammed flags."""
    for path in paths:
        for key, entry in Results(path).entries.items():
            if entry["cost"]["status"] == "ok" and entry["curve"].get("jammed"):
                yield key, entry


def cost_report(paths, span=0.03):
    """A table row per finished run: CPU, steps, iterations and where they go (iteration_shares)."""
    lines = ["| run | CPU [s] | steps | iterations | onset | before onset | of it unjammed within "
             f"{ONSET_BAND:g} below (steps) | the other steps before it | within {span:g} above | after | "
             "costliest step (ρ) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, entry in finished_jammed_runs(paths):
        bed, seed, m, solver, strain = key[:5]
        variant = key[7] if len(key) > 7 else "mono"
        sh = iteration_shares(entry["curve"], span)
        lines.append(f"| {bed} {variant} m = {m:g} {solver} {strain:g} seed {seed} | {entry['cost']['cpu']:.1f} | "
                     f"{entry['cost']['steps']} | {sh['iterations']} | {sh['onset']:.4f} | {sh['before']:.0%} | "
                     f"{sh['band']:.0%} ({sh['band_steps']}) | {sh['before'] - sh['band']:.0%} | "
                     f"{sh['span']:.0%} | {sh['after']:.0%} | {sh['worst']} ({sh['worst_rho']:.4f}) |")
    return "\n".join(lines)


def onset_iterations(curve, band):
    """A run's relaxation iterations in the unjammed and jammed states within `band` of density below and
    above its jamming onset, in all, and in its costliest step."""
    rho, it = np.asarray(curve["rho"], float), np.asarray(curve["iterations"], float)
    onset = jamming_onset(curve)
    below = (rho < onset - 1e-12) & (rho >= onset - band)
    above = (rho >= onset - 1e-12) & (rho < onset + band)
    return {"below": it[below].sum(), "above": it[above].sum(), "total": it.sum(), "worst": it.max()}


def size_report(paths, band=0.01):
    """Per bed and m, mean and standard error over the seeds of onset_iterations and of the CPU per
    iteration: how the onset's iterations grow with the bed."""
    groups = {}
    for key, entry in finished_jammed_runs(paths):
        bed, _, m = key[:3]
        variant = key[7] if len(key) > 7 else "mono"
        row = onset_iterations(entry["curve"], band)
        row["ms"] = 1e3 * entry["cost"]["cpu"] / row["total"]
        groups.setdefault((bed, entry["n"], m, variant), []).append(row)
    lines = [f"| bed (N) | m | variant | seeds | iterations within {band:g} below the onset | within {band:g} above | "
             "all | costliest step | CPU per iteration [ms] |", "|---|---|---|---|---|---|---|---|---|"]
    for (bed, n, m, variant), rows in sorted(groups.items(), key=lambda g: g[0][1:]):
        cells = []
        for name in ("below", "above", "total", "worst", "ms"):
            mean, sem, _ = mean_sem([r[name] for r in rows])
            cells.append(f"{mean:.3f} ± {sem:.3f}" if name == "ms" else f"{mean:,.0f} ± {sem:,.0f}")
        lines.append(f"| {bed} ({n}) | {m:g} | {variant} | {len(rows)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def interpolate(curve, key, rho):
    """The curve's `key` at density rho (nan beyond the recorded states; a run's last state is rho_max up to
    the punch's rounding)."""
    return interpolate_curve(curve["rho"], curve[key], rho, snap=1e-9)


def resample_like_schedule(curve, fine=1e-3, span=0.03, nominal=1.6e-2):
    """The states of a finer path that the jamming schedule would have visited: a state is kept once the density
    has grown by the schedule's log strain since the last kept one, to within a quarter of it (fine below
    onset + span, then doubling each step up to nominal). The per-step lists of the curve come back shortened
    alike."""
    rho = np.asarray(curve["rho"], float)
    end = jamming_onset(curve) + span
    keep, last, strain = [0], rho[0], fine
    for k in range(1, rho.size):
        # rho grows by 1/(1 - strain) per schedule step; two 5e-4 steps fall just short of one 1e-3 step
        if np.log(rho[k] / last) >= -0.75 * np.log1p(-strain):
            keep.append(k)
            last = rho[k]
            if rho[k] >= end:
                strain = min(2.0 * strain, nominal)
    return {key: [v[k] for k in keep] if isinstance(v, list) and len(v) == rho.size else v
            for key, v in curve.items()}


def resample_report(paths, fit_rho_max=None):
    """theta, rho_c and beta of each finished run as it ran and resampled at the schedule's densities
    (resample_like_schedule): whether a difference between paths is the fit's sampling of the same curve."""
    rows = {}
    for key, entry in finished_jammed_runs(paths):
        bed, seed, m, solver, strain = key[:5]
        as_run = curve_fits(entry["curve"], fit_rho_max)
        resampled = curve_fits(resample_like_schedule(entry["curve"]), fit_rho_max)
        rows.setdefault((bed, m, solver, strain), []).append((as_run, resampled))
    lines = ["| bed | m | path | seeds | θ as run | θ resampled | ρ_c as run | ρ_c resampled | β as run | "
             "β resampled |", "|---|---|---|---|---|---|---|---|---|---|"]
    for (bed, m, solver, strain), runs in sorted(rows.items()):
        cells = []
        for k, d in (("theta", 2), ("rho_c", 4), ("beta", 2)):
            for which in (0, 1):
                mean, sem, _ = mean_sem([r[which].get(k, np.nan) for r in runs])
                cells.append(f"{mean:.{d}f} ± {sem:.{d}f}")
        lines.append(f"| {bed} | {m:g} | {solver} {strain:g} | {len(runs)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def mean_sem(values):
    v = np.asarray([x for x in values if np.isfinite(x)], float)
    if v.size == 0:
        return np.nan, np.nan, 0
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else np.nan, int(v.size)


def ensemble_report(paths, densities, fit_rho_max=None):
    """Per setting (bed, m, solver, increment): mean ± standard error over the seeds of the structure, Z and
    sigma at each density, and of the fitted rho_c, theta, beta; the CPU per run."""
    groups = {}
    for path in dict.fromkeys(os.path.realpath(p) for p in paths):  # a file named twice counts once
        states_dir = os.path.splitext(path)[0] + "_states"
        cache_path = os.path.splitext(path)[0] + "_structure.json"
        cache = json.load(open(cache_path)) if os.path.exists(cache_path) else {}
        for key, entry in Results(path).entries.items():
            bed, seed, m, solver, strain, tol, rho_max = key[:7]
            group = (bed, key[7] if len(key) > 7 else "mono", m, solver, strain, rho_max)
            if entry["cost"]["status"] != "ok":
                groups.setdefault(group, []).append(("failed", seed, entry))
                continue
            entry["structure"] = run_structure(entry, states_dir, cache)
            entry["fits"] = curve_fits(entry["curve"], fit_rho_max)
            groups.setdefault(group, []).append(("ok", seed, entry))
        with open(cache_path, "w") as fh:
            json.dump(cache, fh)
    lines = []
    for (bed, variant, m, solver, strain, rho_max), runs in sorted(groups.items()):
        ok = [e for status, _, e in runs if status == "ok"]
        failed = [seed for status, seed, _ in runs if status != "ok"]
        seeds = sorted(seed for status, seed, _ in runs if status == "ok")
        lines += [f"### {bed} ({variant}), m = {m:g}, {solver}, increment {strain:g} (to ρ = {rho_max:g})", "",
                  f"Seeds {', '.join(map(str, seeds))}" + (f"; failed: {', '.join(map(str, failed))}" if failed else "")
                  + f". CPU per run {np.mean([e['cost']['cpu'] for e in ok]):.0f} s, "
                  f"{np.mean([e['cost']['steps'] for e in ok]):.0f} steps.", ""]
        fits = {k: mean_sem([e["fits"].get(k, np.nan) for e in ok]) for k in ("onset", "rho_c", "theta", "beta")}
        fit_range = f" (fits over ρ ≤ {fit_rho_max:g})" if fit_rho_max is not None else ""
        lines.append(f"Jamming onset and fits{fit_range}: "
                     + ", ".join(f"{k} = {v[0]:.4g} ± {v[1]:.2g}" for k, v in fits.items()) + ".")
        lines += ["", "| ρ | crystalline bulk | crystalline near wall | layered bonds | q̄6 | Z | σ_up [Pa] |",
                  "|---|---|---|---|---|---|---|"]
        for rho in densities:
            cells = []
            for k in STRUCTURE_KEYS:
                mu, se, _ = mean_sem([e["structure"].get(f"{rho:g}", {}).get(k, np.nan) for e in ok])
                cells.append(f"{mu:.3f} ± {se:.3f}")
            for k in ("Z", "sigma"):
                mu, se, _ = mean_sem([interpolate(e["curve"], k, rho) for e in ok])
                cells.append(f"{mu:.3f} ± {se:.3f}" if k == "Z" else f"{mu:.3e} ± {se:.1e}")
            if all(c.startswith("nan") for c in cells):
                continue
            lines.append(f"| {rho:.2f} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines), groups


def summary_table(groups, rho):
    """One row per setting: onset, the fits (as ensemble_report computed them), the bulk crystalline fraction, Z
    and sigma_up at density rho, CPU per run; mean ± standard error over the seeds that finished."""
    lines = [f"| bed | path | m | solver | seeds | onset | ρ_c | θ | β | crystalline bulk ({rho:g}) | Z ({rho:g}) "
             f"| σ_up ({rho:g}) [Pa] | CPU per run [s] |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def cell(values, digits):
        mu, se, _ = mean_sem(values)
        return f"{mu:.{digits}f} ± {se:.{digits}f}"
    for (bed, variant, m, solver, strain, rho_max), runs in sorted(groups.items()):
        ok = [e for status, _, e in runs if status == "ok"]
        if not ok:
            continue
        path = (f"schedule {variant.split('+jam')[1].split('/')[0]} → {strain:g}" if "+jam" in variant
                else f"{strain:g}") + (f" ({variant.split('+')[0]})" if not variant.startswith("mono") else "")
        fits = [cell([e["fits"].get(k, np.nan) for e in ok], d)
                for k, d in (("onset", 4), ("rho_c", 4), ("theta", 2), ("beta", 2))]
        crystal = cell([e["structure"].get(f"{rho:g}", {}).get("crystalline_fraction_bulk", np.nan) for e in ok], 3)
        z = cell([interpolate(e["curve"], "Z", rho) for e in ok], 2)
        mu, se, _ = mean_sem([interpolate(e["curve"], "sigma", rho) for e in ok])
        lines.append(f"| {bed} | {path} | {m:g} | {solver} | {len(ok)} | " + " | ".join(fits)
                     + f" | {crystal} | {z} | {mu:.3e} ± {se:.1e} | {np.mean([e['cost']['cpu'] for e in ok]):.0f} |")
    return "\n".join(lines)


def ensemble_figure(groups, bed, variant, m, solver, out, densities):
    """Crystalline fraction (bulk), layered-bond fraction, Z and sigma_up against rho, one line per increment
    (mean ± standard error over the seeds)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    chosen = sorted((k for k in groups if k[0] == bed and k[1] == variant and k[2] == m and k[3] == solver),
                    key=lambda k: -k[4])
    for k in chosen:
        ok = [e for status, _, e in groups[k] if status == "ok"]
        if not ok:
            continue
        label = f"{k[4]:g} ({len(ok)} seeds)"
        for ax, name in zip(axes[:2], ("crystalline_fraction_bulk", "layered_bond_fraction")):
            mu = [mean_sem([e["structure"].get(f"{r:g}", {}).get(name, np.nan) for e in ok]) for r in densities]
            ax.errorbar(densities, [x[0] for x in mu], yerr=np.nan_to_num([x[1] for x in mu]), marker="o", ms=3,
                        capsize=2,
                        label=label)
        grid = np.linspace(min(densities), max(densities), 40)
        for ax, name in zip(axes[2:], ("Z", "sigma")):
            values = np.array([[interpolate(e["curve"], name, r) for r in grid] for e in ok])
            ax.plot(grid, np.nanmean(values, axis=0), label=label)
    axes[0].set_ylabel("crystalline fraction, bulk")
    axes[1].set_ylabel("layered-bond fraction, bulk")
    axes[1].axhline(0.2253, color="grey", ls=":", lw=1, label="isotropic")
    axes[2].set_ylabel("Z (bulk)")
    axes[3].set_ylabel("σ_up [Pa]")
    axes[3].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("ρ")
    axes[0].legend(title="increment", fontsize=7)
    axes[1].legend(fontsize=7)
    fig.suptitle(f"{bed} ({variant}), Storåkers m = {m:g}, {solver}")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def cell_control(args):
    """Frictionless Storakers spheres in a triply periodic cell (no walls), compressed affinely and then
    relaxed by L-BFGS, step by step from a random state below jamming to rho_max: either uniaxially (the
    cell and the centres shrink along z only, the die's strain without its walls) or isotropically (the same
    volume strain on every axis). The crystalline fraction at each --checkpoints packing fraction tells
    whether the uniaxial strain or the walls order the die."""
    from compacta import periodic
    store = Results(args.results)
    law = cp.StorakersPlastic(kappa=245e9, m=args.m)
    for seed in args.seeds:
        key = ("cell", args.mode, args.n, seed, float(args.m), float(args.strain), float(args.rho_max))
        if key in store.entries:
            continue
        scene = periodic.random_cell(args.n, packing_fraction=0.3, radius=220e-6, seed=seed, law=law)
        relax = cp.LbfgsRelaxation(tol=1e-9, label="relax")
        scene.engines = [cp.NeighbourCollider(label="collider"), relax]
        start = cpu_seconds()
        curve, found, pending = [], {}, sorted(args.checkpoints)
        phi = periodic.packing_fraction_of(scene)
        while phi < args.rho_max - 1e-12:
            # the affine step; below rho_start isotropic for every mode (the random start is a fluid)
            volume_strain = min(args.strain, 1.0 - phi / args.rho_max)
            cell = np.array(scene.cell, float)
            if args.mode == "uniaxial" and phi >= args.rho_start:
                scale = np.array([1.0, 1.0, 1.0 - volume_strain])
            else:
                scale = np.full(3, (1.0 - volume_strain) ** (1.0 / 3.0))
            positions = scene.positions * scale
            scene.cell = tuple(cell * scale)
            scene.positions = positions
            scene.run(1)
            phi = periodic.packing_fraction_of(scene)
            state = periodic.state_of(scene)
            curve.append({"phi": phi, "pressure": state["pressure"], "z": state["z"],
                          "iterations": state["iterations"]})
            while pending and phi >= pending[0] - 1e-9:
                target = pending.pop(0)
                out = structure.summary(scene.positions, scene.radii, box=scene.cell)
                found[f"{target:g}"] = {k: float(out[k]) for k in ("crystalline_fraction", "q6bar_mean")}
                found[f"{target:g}"]["phi"] = phi
                print(f"  {args.mode} seed {seed} phi {phi:.4f} crystalline {out['crystalline_fraction']:.3f} "
                      f"q6bar {out['q6bar_mean']:.3f}", flush=True)
        store.add(key, {"cpu": cpu_seconds() - start, "curve": curve, "structure": found})


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    e = sub.add_parser("ensemble", help="seeds x increments x solvers on one bed preset")
    e.add_argument("--bed", default="6k", help="a preset (6k, 20k, 40k) or N:D (R = 220 um)")
    e.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3, 4])
    e.add_argument("--m", nargs="+", type=float, default=[1.0, 10.0])
    e.add_argument("--strains", nargs="+", type=float, default=[3.2e-2, 1.6e-2, 8e-3, 4e-3, 2e-3])
    e.add_argument("--solvers", nargs="+", default=["lbfgs"])
    e.add_argument("--tol", type=float, default=1e-9)
    e.add_argument("--rho-max", type=float, default=0.85)
    e.add_argument("--small-below", type=float, default=0.0,
                   help="increments below this stop at --small-rho-max instead (their cost)")
    e.add_argument("--small-rho-max", type=float, default=0.75)
    e.add_argument("--jamming-increment", type=float, default=0.0,
                   help="the punch's jamming schedule: this increment until the bed has stayed jammed over "
                        "--jamming-span of density (0: none)")
    e.add_argument("--jamming-span", type=float, default=DEFAULTS.jamming_span)
    e.add_argument("--jamming-ramp", type=float, default=DEFAULTS.jamming_ramp,
                   help="growth of the increment per jammed step past the span (2 and --no-jamming-restart "
                        "--jamming-span 0.03 --unjammed-fraction 0: the default before studies/solver_onset.md)")
    e.add_argument("--no-jamming-restart", dest="jamming_restart", action="store_false",
                   help="an unjammed state past the span does not return to the fine increment")
    e.add_argument("--unjammed-fraction", type=float, default=DEFAULTS.unjammed_fraction,
                   help="the unjammed test: no overlap above this fraction of the step's strain (0: 1e-9)")
    e.add_argument("--jamming-from", type=float, default=0.0,
                   help="the schedule's fine steps start at this density (0: at the first step)")
    e.add_argument("--checkpoints", nargs="+", type=float, default=[0.62, 0.65, 0.70, 0.75, 0.80, 0.85, 0.90, 0.95])
    e.add_argument("--variant", default="mono", help="mono, double (double-ended punching), polyS (radii "
                   "shrunk in place to R(1 - S u), u uniform) or depS (deposited with uniform radii of standard "
                   "deviation / mean S) or unloadX (Storakers with elastic unloading at E = X kappa)")
    e.add_argument("--results", required=True, help="JSON-lines file of finished runs, read and appended")
    s = sub.add_parser("same-state", help="one increment from the same states, every solver against gradient flow")
    s.add_argument("--n", type=int, default=1000)
    s.add_argument("--diameter", type=float, default=5.4e-3)
    s.add_argument("--seed", type=int, default=1)
    s.add_argument("--m", type=float, default=1.0)
    s.add_argument("--strain", type=float, default=1.6e-2)
    s.add_argument("--tol", type=float, default=1e-9)
    s.add_argument("--solvers", nargs="+", default=["flow5", "lbfgs", "lbfgs_cap005", "fire", "newton"])
    s.add_argument("--checkpoints", nargs="+", type=float, default=[0.60, 0.62, 0.65, 0.70, 0.75, 0.80, 0.85])
    s.add_argument("--results", required=True, help="JSON-lines file of finished solves, read and appended")
    r = sub.add_parser("same-state-report", help="the same-state tables of finished solves")
    r.add_argument("results", nargs="+")
    q = sub.add_parser("ensemble-report", help="the ensemble tables of finished runs")
    q.add_argument("results", nargs="+")
    q.add_argument("--densities", nargs="+", type=float, default=[0.62, 0.65, 0.70, 0.75, 0.80, 0.85])
    q.add_argument("--fit-rho-max", type=float, default=None,
                   help="fit the curves only up to this density (runs to different densities compare only "
                        "over the same range)")
    q.add_argument("--summary-at", type=float, default=None,
                   help="print only a summary table, one row per setting, with the structure, Z and sigma_up at "
                        "this density")
    q.add_argument("--figure", nargs=5, metavar=("BED", "VARIANT", "M", "SOLVER", "PNG"), action="append",
                   default=[], help="draw one setting's lines over the increments")
    w = sub.add_parser("cost-report", help="where each finished run's iterations go, relative to its onset")
    w.add_argument("results", nargs="+")
    w.add_argument("--span", type=float, default=0.03, help="the density above the onset counted as its span")
    z = sub.add_parser("size-report", help="the iterations around each bed's onset, per bed and m")
    z.add_argument("results", nargs="+")
    z.add_argument("--band", type=float, default=0.01, help="the density below and above the onset counted")
    v = sub.add_parser("resample-fits", help="the fits of each finished run as it ran and at the schedule's "
                                             "densities (1e-3 through onset + 0.03, then doubling to 1.6e-2)")
    v.add_argument("results", nargs="+")
    v.add_argument("--fit-rho-max", type=float, default=None)
    c = sub.add_parser("cell", help="uniaxial or isotropic compression of a periodic cell (no walls)")
    c.add_argument("--mode", choices=["uniaxial", "isotropic"], required=True)
    c.add_argument("--n", type=int, default=2000)
    c.add_argument("--seeds", nargs="+", type=int, default=[1, 2])
    c.add_argument("--m", type=float, default=1.0)
    c.add_argument("--strain", type=float, default=1.6e-2, help="volume strain per step")
    c.add_argument("--rho-start", type=float, default=0.58, help="isotropic below this packing fraction")
    c.add_argument("--rho-max", type=float, default=0.85)
    c.add_argument("--checkpoints", nargs="+", type=float, default=[0.62, 0.65, 0.70, 0.75, 0.80, 0.85])
    c.add_argument("--results", required=True)
    args = ap.parse_args(argv)
    if args.command == "cell":
        cell_control(args)
    if args.command == "ensemble-report":
        text, groups = ensemble_report(args.results, args.densities, args.fit_rho_max)
        print(text if args.summary_at is None else summary_table(groups, args.summary_at))
        for bed, variant, m, solver, png in args.figure:
            ensemble_figure(groups, bed, variant, float(m), solver, png, args.densities)
    if args.command == "cost-report":
        print(cost_report(args.results, args.span))
    if args.command == "size-report":
        print(size_report(args.results, args.band))
    if args.command == "resample-fits":
        print(resample_report(args.results, args.fit_rho_max))
    if args.command == "ensemble":
        ensemble(args)
    elif args.command == "same-state":
        same_state(args)
    elif args.command == "same-state-report":
        for path in args.results:
            print(same_state_table(compare_same_state(path)))


if __name__ == "__main__":
    sys.exit(main())
