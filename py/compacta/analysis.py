"""The per-recording analysis: every statistic of SPEC section 5 for one compaction, as a JSON-ready dict.

    result = analyze("run.h5")               # or analyze(recording)
    result.json                              # the dict of compacta.stats.schema / doc/statistics.md
    compacta.stats.plots.write_all(result, "plots/")
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from . import recording as recording_module
from .recording import RecordingError
from .stats import (compaction_equations, cooper_eaton, coordination, distributions, fabric, jamming, laguerre,
                    radius_limit, reliability, structure)
from .stats.estimate import Estimate, finite_or_none
from .stats.lsq import FitError
from .stats.schema import SCHEMA_NAME, SCHEMA_VERSION
from .validation import analysis_settings

from .stats.coordination import DEFAULT_EPS_TOL, DEFAULT_GAP_IN_RADII  # noqa: F401 (re-exported)
DEFAULT_AUTO_STATES = 8
DEFAULT_BINS = 18
STATE_COST = 160
REQUIRED_OBSERVABLES = ("density", "sigma_upper", "sigma_lower", "die_pressure", "upper_punch_z",
                        "lower_punch_z")
PRESSURES = {"upper": "sigma_upper", "lower": "sigma_lower", "die": "die_pressure"}
# contact regions of the per-state distributions, by the bulk split of Z (coordination.bulk_mask)
PAIR_REGIONS = {"pp": "bulk", "pp_near_wall": "near_wall"}
REGION_TEXT = {"pp": "pair contacts with both particles in the bulk",
               "pp_near_wall": "pair contacts with at least one particle near a wall (not bulk)",
               "pw": "particle-wall contacts (near-wall by construction)"}
CONTACT_KINDS = ("pp", "pp_near_wall", "pw")


@dataclass
class StateSamples:
    """What the plots need beyond the JSON: normalised samples and fitted objects of one state."""

    record: int
    rho: float
    forces: dict = field(default_factory=dict)      # "pp"/"pp_near_wall"/"pw" -> DistributionFit or error text
    radii: dict = field(default_factory=dict)
    force_samples: dict = field(default_factory=dict)   # f / f_av
    radius_samples: dict = field(default_factory=dict)  # a / a_av
    radius_limits: dict = field(default_factory=dict)   # region -> radius_limit JSON, where the form is not identifiable
    axial_cosine: np.ndarray | None = None
    pair_forces: np.ndarray | None = None
    fabric: dict | None = None
    fabric_near_wall: dict | None = None
    structure: dict | None = None                   # structure.summary of the state
    laguerre: dict | None = None                    # laguerre.plot_samples of the state
    bins: int = DEFAULT_BINS


@dataclass
class AnalysisResult:
    json: dict
    curves: dict                       # per-record arrays (the "steps" entry, as numpy)
    jamming_fit: object = None         # jamming.PowerLawFit or None
    pressure_fit: object = None
    pressure_rho_c: float | None = None
    equation_points: tuple | None = None  # (rho, pressure) of the loaded loading branch the equations fit
    states: list = field(default_factory=list)     # StateSamples of the selected states


def hardening_exponent(parameters: dict) -> float:
    """m of F ~ a^(2 + 1/m) of the recorded law (the force-distribution exponent; inf for F ~ a^2), from the law
    rebuilt from the recording's parameters (compacta.laws)."""
    from .laws import from_parameters  # needs the compiled engine, which the statistics do not
    return from_parameters(parameters, "recording parameters", RecordingError).hardening_exponent


def _check_recording(rec) -> None:
    missing = [name for name in REQUIRED_OBSERVABLES if name not in rec.observables]
    if missing:
        raise RecordingError(f"{rec.path}: missing observable(s) {', '.join(missing)} "
                             f"(record the 'punch' field)")
    if "die_radius" not in rec.parameters:
        raise RecordingError(f"{rec.path}: recording parameters lack 'die_radius'")
    for field_name, path in (("positions", "particles/all/position/value"), ("contacts", "contacts/pair"),
                             ("walls", "contacts/wall")):
        rec._require(path, field_name)        # raises RecordingError naming the missing group


def select_states(states, loaded: np.ndarray, n_records: int, auto: int = DEFAULT_AUTO_STATES) -> list:
    """Records for the per-state statistics: "auto" (up to `auto` loaded states evenly spread),
    "all" (every loaded state) or a list of record indices (negative counts from the end)."""
    loaded_records = np.flatnonzero(loaded)
    if states is None or states == "auto":
        if loaded_records.size <= auto:
            return [int(k) for k in loaded_records]
        picks = np.unique(np.round(np.linspace(0, loaded_records.size - 1, auto)).astype(int))
        return [int(loaded_records[p]) for p in picks]
    if states == "all":
        return [int(k) for k in loaded_records]
    chosen = []
    for given in states:
        k = int(given) + n_records if int(given) < 0 else int(given)
        if not 0 <= k < n_records:
            raise ValueError(f"state {given} out of range: the recording has {n_records} records "
                             f"(0 to {n_records - 1}, or -{n_records} to -1 from the end)")
        chosen.append(k)
    return sorted(set(chosen))


def analyze(source, eps_tol: float = DEFAULT_EPS_TOL, gap_in_radii: float = DEFAULT_GAP_IN_RADII,
            rho_c_mode: str = "jamming", states="auto", pressure: str = "upper", jamming_z: str = "all",
            bins: int = DEFAULT_BINS, auto_states: int = DEFAULT_AUTO_STATES,
            structure_neighbours: str = "cutoff", cutoff: float = structure.DEFAULT_CUTOFF,
            equation_range=None, progress=None) -> AnalysisResult:
    """Analyse a recording (path or open Recording).

    rho_c_mode: "jamming" (pressure fit at the jamming fit's rho_c) or "free"; pressure: which stress is
    fitted ("upper", "lower" or "die"); jamming_z: the coordination fitted ("all" bulk particles or
    "non_rattlers"); structure_neighbours: the bonds of the bond-order statistics, "cutoff" (pairs
    closer than cutoff (R_i + R_j)) or "contacts" (the non-zero contacts); equation_range: the pressure window
    (low, high) in Pa, either end None, of the Heckel, Kawakita and Cooper-Eaton fits (None: every loaded
    state).
    progress: an optional callable(done, total) over the work units (each record's coordination, then each
    state's statistics).
    """
    if structure_neighbours not in ("cutoff", "contacts"):
        raise ValueError(f"structure_neighbours must be 'cutoff' or 'contacts', got {structure_neighbours!r}")
    analysis_settings(eps_tol, gap_in_radii, bins, cutoff)
    if rho_c_mode not in ("jamming", "free"):
        raise ValueError(f"rho_c_mode must be 'jamming' or 'free', got {rho_c_mode!r}")
    if pressure not in PRESSURES:
        raise ValueError(f"pressure must be one of {sorted(PRESSURES)}, got {pressure!r}")
    if jamming_z not in ("all", "non_rattlers"):
        raise ValueError(f"jamming_z must be 'all' or 'non_rattlers', got {jamming_z!r}")
    started = time.perf_counter()
    owned = not hasattr(source, "pair_contacts")
    rec = recording_module.open(source) if owned else source
    try:
        return _analyze(rec, eps_tol, gap_in_radii, rho_c_mode, states, pressure, jamming_z, bins,
                        auto_states, started, structure_neighbours, cutoff, equation_range,
                        progress or (lambda done, total: None))
    finally:
        if owned:
            rec.close()


def _analyze(rec, eps_tol, gap_in_radii, rho_c_mode, states, pressure, jamming_z, bins, auto_states, started,
             structure_neighbours, cutoff, equation_range, progress):
    _check_recording(rec)
    m = hardening_exponent(rec.parameters)
    n_records = len(rec)
    if n_records == 0:
        raise RecordingError(f"{rec.path}: the recording has no complete records")
    radii = rec.radii
    radius = float(radii.mean()) if radii.size else 0.0
    gap = gap_in_radii * radius
    die_radius = float(rec.parameters["die_radius"])
    obs = rec.observables

    # ---- per-record coordination
    rows = []
    # A state's statistics cost about as much as STATE_COST records' coordination (a 300-sphere run: 0.86 s
    # per state against 0.0052 s per record, its JSON timing): progress counts in those units, so that the
    # time left it shows is roughly right.
    expected = n_records + STATE_COST * (auto_states if states in (None, "auto") else
                                         n_records if states == "all" else len(states))
    network = []     # the same count at the solvers' force threshold (coordination.NETWORK_EPS)
    for k in range(n_records):
        positions, pairs, walls = rec.positions(k), rec.pair_contacts(k), rec.wall_contacts(k)
        punches = float(obs["lower_punch_z"][k]), float(obs["upper_punch_z"][k])
        rows.append(coordination.coordination(positions, radii, pairs, walls, die_radius, *punches, eps_tol, gap))
        network.append(coordination.coordination(positions, radii, pairs, walls, die_radius, *punches,
                                                 coordination.NETWORK_EPS, gap))
        progress(k + 1, expected)
    curves = {
        "record": np.arange(n_records),
        "step": np.asarray(rec.steps, np.int64)[:n_records] if len(rec.steps) else np.arange(n_records),
        "rho": np.asarray(obs["density"], float),
        "sigma_upper": np.asarray(obs["sigma_upper"], float),
        "sigma_lower": np.asarray(obs["sigma_lower"], float),
        "die_pressure": np.asarray(obs["die_pressure"], float),
        "Z": np.array([r.z for r in rows]),
        "Z_non_rattlers": np.array([r.z_non_rattlers for r in rows]),
        "n_bulk": np.array([r.n_bulk for r in rows]),
        "n_bulk_non_rattlers": np.array([r.n_bulk_non_rattlers for r in rows]),
        "n_rattlers": np.array([r.n_rattlers for r in rows]),
        "n_pp_nonzero": np.array([r.n_pp_nonzero for r in rows]),
        "n_pw_nonzero": np.array([r.n_pw_nonzero for r in rows]),
        "Z_network": np.array([r.z_non_rattlers for r in network]),
        "isostatic_ratio_network": np.array([r.isostatic_ratio for r in network]),
    }
    # A state carries load when the solver says it is jammed (or, without that observable, when the
    # driven punch feels a force) and it has force-carrying contacts.
    jammed = obs["jammed"] > 0.5 if "jammed" in obs else curves["sigma_upper"] > 0
    curves["loaded"] = np.asarray(jammed, bool) & (curves["n_pp_nonzero"] > 0)
    t_coordination = time.perf_counter() - started

    result = AnalysisResult(json={}, curves=curves)
    # The curve fits take the loading branch: the records up to the densest one. A run that unloads
    # (springback) or backs off has a second branch with another law (elastic unloading), which one power
    # law through both would blur into neither (reliability.py says so in the fits' warnings).
    peak = int(np.argmax(curves["rho"]))
    branch = {"peak_record": peak, "unloading_records": int(n_records - 1 - peak)}
    loaded = curves["loaded"] & (curves["record"] <= peak)

    # ---- jamming fit
    z_fit = curves["Z"] if jamming_z == "all" else curves["Z_non_rattlers"]
    # The densest state seen unjammed below every loaded one: jamming happened above it.
    on_branch = curves["record"] <= peak
    below = (~loaded & on_branch & (curves["rho"] < curves["rho"][loaded].min()) if loaded.any()
             else ~loaded & on_branch)
    rho_floor = float(curves["rho"][below].max()) if below.any() else None
    try:
        jam = jamming.fit_jamming(curves["rho"][loaded], z_fit[loaded], rho_floor=rho_floor)
        result.jamming_fit = jam
        jamming_json = {name: jam[name].to_json() for name in jamming.JAMMING_PARAMETERS}
        jamming_json["fit"] = jam.fit.summary_json()
        jamming_json["coordination"] = jamming_z
    except FitError as err:
        jam = None
        jamming_json = {"error": str(err)}
    jamming_json["onset"] = _onset_json(curves["rho"], loaded, rho_floor)
    jamming_json["network_at_onset"] = _network_json(curves, loaded)

    # ---- pressure fit
    sigma = curves[PRESSURES[pressure]]
    pressure_json = {"sigma": PRESSURES[pressure], "rho_c_mode": rho_c_mode}
    try:
        if rho_c_mode == "jamming":
            if jam is None:
                raise FitError("pressure fit at the jamming rho_c: the jamming fit failed "
                               f"({jamming_json['error']}); a free rho_c (--rho-c free) does not need it")
            rho_c_est = jam["rho_c"]
            pfit = jamming.fit_pressure(curves["rho"][loaded], sigma[loaded], float(rho_c_est.value))
            pressure_json["rho_c"] = rho_c_est.to_json()
            envelope = jamming.pressure_envelope(curves["rho"][loaded], sigma[loaded], rho_c_est)
        else:
            pfit = jamming.fit_pressure(curves["rho"][loaded], sigma[loaded], None, rho_floor=rho_floor)
            rho_c_est = pfit["rho_c"]
            pressure_json["rho_c"] = rho_c_est.to_json()
            envelope = {}
        result.pressure_fit = pfit
        result.pressure_rho_c = float(rho_c_est.value)
        for name in ("K", "beta"):
            pressure_json[name] = pfit[name].to_json()
            if name in envelope:
                pressure_json[name]["ci95_including_rho_c"] = [finite_or_none(v) for v in envelope[name]]
        if rec.parameters.get("law") == "storakers" and rec.parameters.get("kappa"):
            kappa = float(rec.parameters["kappa"])
            pressure_json["K_over_kappa"] = pfit["K"].mapped(lambda v: v / kappa).to_json()
        pressure_json["fit"] = pfit.fit.summary_json()
        pressure_json["fit"]["space"] = "log sigma"
    except FitError as err:
        pressure_json["error"] = str(err)

    # ---- compaction equations, over the same loaded states of the loading branch
    initial = float(rec.parameters.get("initial_density", curves["rho"][0]))
    result.equation_points = (curves["rho"][loaded], sigma[loaded])
    equations_json = {"sigma": PRESSURES[pressure], "initial_density": initial,
                      **compaction_equations.fit_equations(*result.equation_points, initial, equation_range),
                      "cooper_eaton": cooper_eaton.fit_json(*result.equation_points, initial, equation_range)}
    t_fits = time.perf_counter() - started - t_coordination

    # ---- per-state distributions and fabric
    chosen = select_states(states, curves["loaded"], n_records, auto_states)    # both branches: states, not a law
    forces_states, radii_states, fabric_states, structure_states, laguerre_states = [], [], [], [], []
    t_structure = t_laguerre = 0.0
    total = n_records + STATE_COST * len(chosen)
    for done, k in enumerate(chosen, 1):
        walls = {"die_radius": die_radius, "lower_z": float(obs["lower_punch_z"][k]),
                 "upper_z": float(obs["upper_punch_z"][k])}
        # read once: the distributions, the structure and the cells all take this state's centres and contacts
        positions, pairs = rec.positions(k), rec.pair_contacts(k)
        bulk = coordination.bulk_mask(positions, walls["die_radius"], walls["lower_z"], walls["upper_z"], gap)
        sample = _state_statistics(k, pairs, rec.wall_contacts(k), bulk, radii, eps_tol, m, bins)
        t0 = time.perf_counter()
        sample.structure = structure.summary(positions, radii, walls=walls, contacts=pairs,
                                             eps_tol=eps_tol, gap_in_radii=gap_in_radii,
                                             neighbours=structure_neighbours, cutoff=cutoff)
        t_structure += time.perf_counter() - t0
        t0 = time.perf_counter()
        laguerre_states.append(_laguerre_state(positions, radii, walls, bulk, sample))
        t_laguerre += time.perf_counter() - t0
        sample.rho = float(curves["rho"][k])
        result.states.append(sample)
        head = {"record": k, "step": int(curves["step"][k]), "rho": sample.rho}
        forces_states.append({**head, **{c: _fit_json(sample.forces[c], c) for c in CONTACT_KINDS}})
        radii_states.append({**head, **{c: _fit_json(sample.radii[c], c) for c in CONTACT_KINDS}})
        for c, limit in sample.radius_limits.items():
            radii_states[-1][c]["limit"] = _json_clean(limit)
        fabric_states.append({**head, "region": "bulk", **_fabric_json(sample.fabric),
                              "near_wall": _fabric_json(sample.fabric_near_wall)})
        structure_states.append({**head, **_structure_json(sample.structure)})
        laguerre_states[-1] = {**head, **laguerre_states[-1]}
        progress(n_records + STATE_COST * done, total)
    t_states = time.perf_counter() - started - t_coordination - t_fits

    result.json = {
        "schema": SCHEMA_NAME,
        "schema_version": SCHEMA_VERSION,
        "source": {"path": os.path.abspath(rec.path), "records": n_records,
                   "format_version": recording_module.FORMAT_VERSION},
        "parameters": _json_clean(rec.parameters),
        "settings": {"eps_tol": eps_tol, "gap_in_radii": gap_in_radii, "gap": gap, "radius": radius,
                     "rho_c_mode": rho_c_mode, "pressure": pressure, "jamming_z": jamming_z,
                     "states": chosen, "bins": bins, "m": finite_or_none(m), "q": distributions.hardening_q(m)},
        "steps": {name: _json_clean(values.tolist()) for name, values in curves.items()},
        "branch": branch,
        "jamming": jamming_json,
        "pressure": pressure_json,
        "compaction_equations": equations_json,
        "forces": {"form": "P(f/f_av) ~ x^(q(gamma-1)) exp[-(lambda |x^q - f_0|)^alpha], SPEC 5",
                   "regions": REGION_TEXT,
                   "states": forces_states},
        "radii": {"form": "P(a/a_av) ~ x^(3(gamma-1)) exp[-(lambda |x^3 - a_0|)^alpha], SPEC 5",
                  "regions": REGION_TEXT,
                  "states": radii_states},
        "regions": dict(REGION_TEXT, bulk=f"particle centre at least gap = {gap_in_radii:g} R from the die wall "
                                          "and both punches (the split of Z)"),
        "fabric": {"bins": bins, "contacts": "non-zero pair contacts; all/strong: both particles in the bulk, "
                                             "near_wall: the other pair contacts",
                   "states": fabric_states},
        "structure": {"neighbours": structure_neighbours,
                      "cutoff": cutoff if structure_neighbours == "cutoff" else None,
                      "neighbour_rule": (f"pairs closer than {cutoff:g} (R_i + R_j)" if structure_neighbours == "cutoff"
                                         else f"non-zero pair contacts (gamma/(R_i + R_j) > {eps_tol:g})"),
                      "solid_threshold": structure.SOLID_THRESHOLD, "min_solid_bonds": structure.MIN_SOLID_BONDS,
                      "layered_bonds": "bulk non-zero pair contacts (both ends bulk) with polar angle from the "
                                       "die axis within 6 deg of 90 or 35.26 deg",
                      "states": structure_states},
        "laguerre": {"facets": laguerre.DEFAULT_FACETS, "definitions": laguerre.DEFINITIONS,
                     "states": laguerre_states},
        "timing": {"seconds": time.perf_counter() - started, "coordination_seconds": t_coordination,
                   "fits_seconds": t_fits, "states_seconds": t_states, "structure_seconds": t_structure,
                   "laguerre_seconds": t_laguerre},
    }
    reliability.mark(result.json, np.flatnonzero(loaded))
    return result


def _onset_json(rho, loaded, rho_floor) -> dict:
    """Where the recording brackets the jamming point: between the densest state seen unjammed below every
    loaded one and the first loaded state. rho_c lies in that bracket, and theta is decided by the states within
    ~0.01 of it (studies/physics_validation.md), so a bracket as wide as a nominal increment (~0.01 of density at
    1.6e-2 per step) says the path jumped over the onset and the fit cannot resolve it."""
    first = float(rho[loaded].min()) if loaded.any() else None
    width = None if first is None or rho_floor is None else first - rho_floor
    return {"last_unjammed_rho": rho_floor, "first_loaded_rho": first, "width": width}


def _network_json(curves: dict, loaded: np.ndarray) -> dict | None:
    """The force network of the first loaded state, counted at the solvers' force threshold: frictionless
    spheres jam isostatic, Z = 6 in the bulk and N_c / (3 N_nr) = 1 (doc/statistics.md). None without a
    loaded state."""
    if not loaded.any():
        return None
    k = int(np.flatnonzero(loaded)[0])
    return {"eps": coordination.NETWORK_EPS, "record": int(curves["record"][k]), "rho": float(curves["rho"][k]),
            "Z": finite_or_none(float(curves["Z_network"][k])),
            "isostatic_ratio": finite_or_none(float(curves["isostatic_ratio_network"][k]))}


def _state_statistics(k, pairs, wall_contacts, bulk, radii, eps_tol, m, bins) -> StateSamples:
    """Distributions and fabric of record k's contacts, in the regions of the bulk split (REGION_TEXT; bulk: the
    particles' mask, coordination.bulk_mask)."""
    pp = coordination.nonzero_pairs(pairs, radii, eps_tol)
    pp_bulk = pp & bulk[pairs["i"]] & bulk[pairs["j"]]
    pw = coordination.nonzero_walls(wall_contacts, radii, eps_tol)
    sample = StateSamples(record=k, rho=float("nan"), bins=bins)
    for contact, group, mask in (("pp", pairs, pp_bulk), ("pp_near_wall", pairs, pp & ~pp_bulk),
                                 ("pw", wall_contacts, pw)):
        f = group["force"][mask]
        a = group["contact_radius"][mask]
        kind = "pw" if contact == "pw" else "pp"
        sample.forces[contact] = _try_fit(lambda: distributions.fit_forces(f, m, kind))
        sample.radii[contact] = _try_fit(lambda: distributions.fit_radii(a))
        if not isinstance(sample.radii[contact], str) and not sample.radii[contact].identifiable:
            # what one state can fix: the form's two-parameter limit (radius_limit.py)
            limit = _try_fit(lambda: radius_limit.fit_radius_limit(a))
            if not isinstance(limit, str):
                sample.radius_limits[contact] = limit
        sample.force_samples[contact] = f / f.mean() if f.size else f
        sample.radius_samples[contact] = a / a.mean() if a.size else a
    sample.pair_forces = pairs["force"][pp_bulk]
    sample.axial_cosine = fabric.axial_cosine(pairs["normal"][pp_bulk])
    sample.fabric = fabric.fabric_summary(pairs["normal"][pp_bulk], sample.pair_forces, bins)
    near = pp & ~pp_bulk
    sample.fabric_near_wall = fabric.fabric_summary(pairs["normal"][near], pairs["force"][near], bins)
    return sample


def _laguerre_state(positions, radii, walls, bulk, sample) -> dict:
    """The Laguerre-cell block of one state (laguerre.summary; its figures' samples go to sample.laguerre); an
    error text if the cells cannot be made."""
    try:
        cells = laguerre.LaguerreCells().compute(positions=positions, radii=radii, die_radius=walls["die_radius"],
                                                 lower_z=walls["lower_z"], upper_z=walls["upper_z"])
    except ValueError as err:      # InputError: e.g. a centre outside the die
        return {"error": str(err)}
    sample.laguerre = laguerre.plot_samples(cells, bulk)
    return _json_clean(laguerre.summary(cells, bulk=bulk))


def _structure_json(summary: dict) -> dict:
    """The structure summary without the per-particle arrays; profiles and g(r) as lists."""
    keep = {k: v for k, v in summary.items() if k != "per_particle"}
    return _json_clean(keep)


def _try_fit(make):
    try:
        return make()
    except FitError as err:
        return str(err)


def _fit_json(fit, contact):
    out = {"error": fit} if isinstance(fit, str) else _json_clean(fit.to_json())
    out["region"] = REGION_TEXT[contact]
    return out


def _fabric_json(summary: dict) -> dict:
    def convert(value):
        if isinstance(value, Estimate):
            return value.to_json()
        if isinstance(value, dict):
            return {k: convert(v) for k, v in value.items()}
        return _json_clean(value)
    return convert(summary)


def _json_clean(value):
    """Plain JSON types; NaN and infinity -> null."""
    if isinstance(value, dict):
        return {str(k): _json_clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_clean(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return _json_clean(value.tolist())
    if value is None or isinstance(value, str):
        return value
    return str(value)
