"""The campaign's cost before it starts, from the measured compaction times of studies/performance.md and
studies/solver_onset.md.

MEASURED holds CPU seconds of one compaction to rho = 0.95 at the defaults of that time (tol 1e-9, 1.6e-2 per
step, grid neighbours), one core each, from studies/performance.md:

- "L-BFGS against FIRE, 6k bed to rho = 0.95": FIRE and L-BFGS at m = 1, 5, 10, 17;
- "The large beds to rho = 0.95": 20k m = 1, 10 and 40k m = 1, 10 with L-BFGS (40k m = 1: 2 142.0 s) and FIRE.

Newton has no measured row on these beds; it is estimated at 3x FIRE (its ratio on 1000 spheres, the same
doc's remark on CompactionSettings.relaxation).

The estimate is crude, and says how:

- between measured m values, linear in m; outside them, the nearest measured value;
- a bed that is not a preset: the 6k time scaled by (N / 6512)^p, p fitted to the three presets' mean times
  (p ~ 1.9: more spheres, and more iterations per increment);
- rho_max: the cost of a compaction sits in the jamming onset (40-55 % of the iterations in its worst
  increment) and in the steps after it, so half the time is charged to reaching jamming (rho ~ 0.62) and half
  in proportion to the steps from 0.62 to rho_max; below 0.62 a run is charged 5 %;
- the increment: time in proportion to the number of steps, ln(1 - 0.016) / ln(1 - strain_increment) (8e-3 per step
  cost 1.9x and 2.4x at m = 1 and 10, studies/performance.md);
- the jamming schedule (jamming_increment > 0, the default): MEASURED is the uniform path, so the schedule's
  extra CPU is added: SCHEDULE_EXTRA_6K, the default's CPU to rho = 0.95 on the 6k bed minus the uniform path's
  (MEASURED), a line in m fitted to the compaction CPU of the study's 24 runs of the 6k bed (15 exponents, 4
  seeds at m = 1, 3, 10; studies/study.md), which ran two at a time on the machine's two cores (one such run
  alone took 275.5 s at m = 1 and 239.2 s at m = 10, studies/solver_onset.md); scaled by (N / 6512)^p like
  the bed and by 1e-3 / jamming_increment (the fine steps' number). On a bed larger than the 6k that is an
  extrapolation, and near its jamming point a large bed's fine step costs more than the 6k's scaled (on the
  20k bed the default took 1.0-2.0x this estimate; the schedule before it failed at the 40k bed's jamming
  point), so describe() calls the estimate of such runs a lower bound, unless SCHEDULE_MEASURED holds them;
- the default path (all compaction settings at their defaults but rho_max) on a preset where it was run to
  rho = 0.95, SCHEDULE_MEASURED: the mean of those runs, whatever m (their spread between m is the jamming
  point's, path to path, not a trend: 4 777-9 540 s at m = 10-17 on the 20k bed), scaled for rho_max as
  above. The 20k values are the solve seconds summed over the steps of the study's runs (studies/study.md,
  "Bed size": wall seconds on a core shared with the other worker; the runs resumed across clients, so their
  CPU counters cover only part of them);
- beyond the compactions of MEASURED, what a campaign also spends (`estimate`), measured on the tiny table of
  tests/python/campaign/campaign_support.py (200 spheres to rho = 0.70, one analysed state; 315-320 steps per run)
  with getrusage over the client and its workers:

  - per step, STEP_SECONDS of fixed cost (the Python step loop, the recorder's flush, the collider's
    bookkeeping): the tiny runs took 1.05 s of compaction CPU against 0.33 s from MEASURED scaled down, 2.3 ms
    per step more; negligible on a large bed, most of the cost of a small one;
  - the analysis: ANALYSIS_RECORD_SECONDS per record (the coordination of every record: a constant, the
    reading of the record, and a part per sphere) plus ANALYSIS_STATE_SECONDS per analysed state (its
    distributions, fabric and structure; a constant and a part per sphere). From the tiny table's analyses
    (1.05-1.19 s CPU for 315-320 records and one state: 2.3-2.7 ms per record) and the study's 6k analyses
    on the default path (studies/study.md: 250-276 records and 8 states, 2.6-9.6 ms per record, 0.83-1.77 s
    per state, the machine's two cores shared by two runs);
  - the steps (for both): the fine increment from RHO0_TYPICAL (a deposited bed's density, 0.41-0.45 on small
    beds) to the onset, the ramp back to the nominal increment (ln(strain / fine) / ln(ramp) steps), and the
    nominal increment to rho_max;
  - per campaign CLIENT_SECONDS (planning, the summary and its figures) and per worker process
    WORKER_START_SECONDS (its imports): the tiny table's client and one worker took 1.84-1.87 s besides the
    runs, for 1 and for 3 runs; a second worker 0.5 s more.
"""
from __future__ import annotations

import math

import numpy as np

REFERENCE_RHO, REFERENCE_STRAIN, ONSET_RHO = 0.95, 1.6e-2, 0.62
NEWTON_OVER_FIRE = 3.0
SCHEDULE_REFERENCE_INCREMENT = 1e-3
# CPU s: 6k to rho = 0.95, the default minus the uniform path (MEASURED): the line in m fitted to the study's
# 24 runs of the 6k bed (262.1 + 8.81 m; residual standard deviation 84 s a run), given by its ends
SCHEDULE_EXTRA_6K = {1: 270.9, 17: 411.9}
MEASURED = {   # preset -> solver -> {m: CPU seconds to rho 0.95}
    "6k": {"lbfgs": {1: 79.8, 5: 64.8, 10: 86.0, 17: 85.3},
           "fire": {1: 96.3, 5: 149.3, 10: 154.6, 17: 148.2}},
    "20k": {"lbfgs": {1: 723.8, 10: 743.2}, "fire": {1: 1215.6, 10: 1097.4}},
    "40k": {"lbfgs": {1: 2142.0, 10: 2945.6}, "fire": {1: 2676.1, 10: 3988.9}},
}
PRESET_N = {"6k": 6512, "20k": 22180, "40k": 39914}
RHO0_TYPICAL = 0.45
STEP_SECONDS = 2.3e-3
ANALYSIS_RECORD_SECONDS = (2.4e-3, 1.6e-7)  # per record: constant, per sphere
ANALYSIS_STATE_SECONDS = (0.3, 1.5e-4)    # per analysed state: constant, per sphere
CLIENT_SECONDS = 1.4
WORKER_START_SECONDS = 0.5
SCHEDULE_MEASURED_N = PRESET_N["6k"]  # the largest bed whose schedule cost the extrapolation reproduces
# seconds of the default path to rho = 0.95 where it was run on a larger preset (m = 10, 11, 13, 15, 17 on 20k)
SCHEDULE_MEASURED = {"20k": (6435.0, 9540.0, 9093.0, 4777.0, 7621.0)}
DEFAULT_PATH = {"strain_increment": REFERENCE_STRAIN, "jamming_increment": SCHEDULE_REFERENCE_INCREMENT,
                "relaxation": "lbfgs", "tol": 1e-9}


def _at_m(points: dict, m: float) -> float:
    ms = sorted(points)
    return float(np.interp(m, ms, [points[k] for k in ms]))


def size_exponent(solver: str = "lbfgs") -> float:
    """p in time ~ N^p, least squares in log-log over the presets' mean measured times."""
    n = [PRESET_N[p] for p in MEASURED]
    t = [np.mean(list(MEASURED[p][solver].values())) for p in MEASURED]
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def _measured_default_path(spec) -> bool:
    """Whether SCHEDULE_MEASURED holds the run's bed and the run takes the default path."""
    name = spec.bed["name"]
    return (name in SCHEDULE_MEASURED and spec.bed["n"] == PRESET_N.get(name)
            and all(spec.compaction.get(key, value) == value for key, value in DEFAULT_PATH.items()))


def _rho_max_share(rho_max: float) -> float:
    """The share of a compaction to rho = 0.95 that one to rho_max costs (the module docstring)."""
    if rho_max <= ONSET_RHO:
        return 0.05
    return 0.5 + 0.5 * math.log(rho_max / ONSET_RHO) / math.log(REFERENCE_RHO / ONSET_RHO)


def run_seconds(spec) -> float:
    """Estimated CPU seconds of one compaction (see the module docstring for how)."""
    comp = spec.compaction
    rho_max = float(comp.get("rho_max", REFERENCE_RHO))
    if _measured_default_path(spec):
        return float(np.mean(SCHEDULE_MEASURED[spec.bed["name"]])) * _rho_max_share(rho_max)
    solver = comp.get("relaxation", "lbfgs")
    table_solver = "fire" if solver == "newton" else solver
    if table_solver not in ("lbfgs", "fire"):
        table_solver = "lbfgs"
    name, n = spec.bed["name"], spec.bed["n"]
    if name in MEASURED and n == PRESET_N[name]:
        seconds = _at_m(MEASURED[name][table_solver], spec.m)
    else:
        seconds = _at_m(MEASURED["6k"][table_solver], spec.m) * (n / PRESET_N["6k"]) ** size_exponent(table_solver)
    if solver == "newton":
        seconds *= NEWTON_OVER_FIRE
    seconds *= _rho_max_share(rho_max)
    strain = float(comp.get("strain_increment", REFERENCE_STRAIN))
    seconds *= math.log1p(-REFERENCE_STRAIN) / math.log1p(-strain)
    jamming = float(comp.get("jamming_increment", 0.0))
    if jamming > 0:
        extra = _at_m(SCHEDULE_EXTRA_6K, spec.m) * (n / PRESET_N["6k"]) ** size_exponent(table_solver)
        seconds += extra * SCHEDULE_REFERENCE_INCREMENT / jamming * (1.0 if rho_max > ONSET_RHO else 0.5)
    return seconds


def schedule_unmeasured(spec) -> bool:
    """Whether a run takes the jamming schedule on a bed larger than SCHEDULE_MEASURED_N, where the schedule's
    extrapolated cost is low (studies/performance.md): its estimate is a lower bound. A run of
    SCHEDULE_MEASURED is not."""
    return (float(spec.compaction.get("jamming_increment", 0.0)) > 0 and spec.bed["n"] > SCHEDULE_MEASURED_N
            and not _measured_default_path(spec))


def steps(spec) -> float:
    """Estimated steps (= records) of one compaction: the fine increment from RHO0_TYPICAL to the onset, the
    ramp back, the nominal increment to rho_max (see the module docstring)."""
    comp = spec.compaction
    rho_max = float(comp.get("rho_max", REFERENCE_RHO))
    strain = float(comp.get("strain_increment", REFERENCE_STRAIN))
    fine = float(comp.get("jamming_increment", 0.0))

    def over(low, high, increment):
        return max(math.log(high / low), 0.0) / -math.log1p(-increment)
    if fine <= 0:
        return over(RHO0_TYPICAL, rho_max, strain)
    onset = min(ONSET_RHO, rho_max)
    ramp = float(comp.get("jamming_ramp", 10 ** 0.1))
    ramp_steps = math.log(strain / fine) / math.log(ramp) if strain > fine and ramp > 1 and rho_max > onset else 0.0
    return over(RHO0_TYPICAL, onset, fine) + ramp_steps + over(onset, rho_max, strain)


def analysis_seconds(spec) -> float:
    """Estimated CPU seconds of one run's analysis (see the module docstring)."""
    n = spec.bed["n"]
    chosen = spec.analysis.get("states", "auto")
    states = (len(chosen) if isinstance(chosen, list) else
              int(spec.analysis.get("auto_states", 8)) if chosen == "auto" else steps(spec) / 10)
    per_record = ANALYSIS_RECORD_SECONDS[0] + ANALYSIS_RECORD_SECONDS[1] * n
    return steps(spec) * per_record + states * (ANALYSIS_STATE_SECONDS[0] + ANALYSIS_STATE_SECONDS[1] * n)


def estimate(specs, workers: int, analysed=()) -> dict:
    """The campaign's CPU and wall seconds: per run its compaction (run_seconds, plus STEP_SECONDS per step)
    and its analysis; per run of `analysed` (a recording exists: it is only analysed) its analysis; per
    campaign the client's and the worker processes' fixed costs."""
    specs, analysed = list(specs), list(analysed)
    compaction = [run_seconds(s) + STEP_SECONDS * steps(s) for s in specs] + [0.0] * len(analysed)
    analysis = [analysis_seconds(s) for s in specs + analysed]
    per_run = [c + a for c, a in zip(compaction, analysis)]
    processes = min(max(workers, 1), len(per_run))
    overhead = (CLIENT_SECONDS + WORKER_START_SECONDS * processes) if per_run else 0.0
    total = float(sum(per_run)) + overhead
    # Runs are whole: the wall time is at least the longest run, and at least the total spread over the workers.
    wall = max(sum(per_run) / max(workers, 1), max(per_run, default=0.0)) + overhead / max(processes, 1)
    return {"runs": len(per_run), "cpu_seconds": total, "workers": workers, "wall_seconds": wall,
            "per_run": per_run, "compaction_seconds": float(sum(compaction)), "analysis_seconds": float(sum(analysis)),
            "overhead_seconds": overhead, "unmeasured": sum(schedule_unmeasured(s) for s in specs),
            "measured_path": sum(_measured_default_path(s) for s in specs),
            "analysis_only": len(analysed)}


def _spread() -> str:
    """How far the measured runs of SCHEDULE_MEASURED lie from their bed's mean, e.g. "0.6-1.2x"."""
    ratios = [v / np.mean(values) for values in SCHEDULE_MEASURED.values() for v in values]
    return f"{min(ratios):.1f}-{max(ratios):.1f}x"


def describe(est: dict) -> str:
    only = f" ({est['analysis_only']} only analysed)" if est.get("analysis_only") else ""
    text = (f"estimated cost: {est['runs']} run(s){only}, {_hms(est['cpu_seconds'])} CPU, ~{_hms(est['wall_seconds'])} "
            f"wall on {est['workers']} worker(s): compactions {_hms(est['compaction_seconds'])}, analyses "
            f"{_hms(est['analysis_seconds'])}, start-up and report {_hms(est['overhead_seconds'])} (from "
            f"studies/performance.md, studies/solver_onset.md and a measured tiny table; crude, see "
            f"compacta/campaign/cost.py)")
    if est.get("measured_path"):
        text += (f"; {est['measured_path']} run(s) take the default path on a bed where it was measured "
                 f"({', '.join(SCHEDULE_MEASURED)}): the mean of those runs, which spread {_spread()} about "
                 f"it (studies/study.md)")
    if est.get("unmeasured"):
        text += (f"; a lower bound: {est['unmeasured']} run(s) take the jamming schedule on a bed larger than "
                 f"{SCHEDULE_MEASURED_N} spheres, whose cost there is extrapolated from the 6k bed and not "
                 f"measured to rho = 0.95 (studies/solver_onset.md). "
                 f"jamming_increment = 0 gives the uniform path, whose cost is measured")
    return text


def _hms(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"
