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
  (MEASURED), at m = 1 and 10 (studies/solver_onset.md), linear in m between them, scaled by (N / 6512)^p like
  the bed and by 1e-3 / jamming_increment (the fine steps' number). On the 20k and 40k beds that is an
  extrapolation: the default has not been run on them to rho = 0.95, and near its jamming point a large bed's
  fine step costs more than the 6k's scaled (the schedule before this one took about 1.4x its estimate on the
  20k bed, and failed at the 40k bed's jamming point), so describe() calls the estimate of runs above the 6k a
  lower bound;
- the analysis is not included (doc/campaign.md gives its measured share on the 6k campaign).
"""
from __future__ import annotations

import math

import numpy as np

REFERENCE_RHO, REFERENCE_STRAIN, ONSET_RHO = 0.95, 1.6e-2, 0.62
NEWTON_OVER_FIRE = 3.0
SCHEDULE_REFERENCE_INCREMENT = 1e-3
SCHEDULE_EXTRA_6K = {1: 275.5 - 79.8, 10: 239.2 - 86.0}  # CPU s: 6k to rho = 0.95, the default minus the uniform path
MEASURED = {   # preset -> solver -> {m: CPU seconds to rho 0.95}
    "6k": {"lbfgs": {1: 79.8, 5: 64.8, 10: 86.0, 17: 85.3},
           "fire": {1: 96.3, 5: 149.3, 10: 154.6, 17: 148.2}},
    "20k": {"lbfgs": {1: 723.8, 10: 743.2}, "fire": {1: 1215.6, 10: 1097.4}},
    "40k": {"lbfgs": {1: 2142.0, 10: 2945.6}, "fire": {1: 2676.1, 10: 3988.9}},
}
PRESET_N = {"6k": 6512, "20k": 22180, "40k": 39914}
SCHEDULE_MEASURED_N = PRESET_N["6k"]  # the largest bed whose schedule cost the extrapolation reproduces


def _at_m(points: dict, m: float) -> float:
    ms = sorted(points)
    return float(np.interp(m, ms, [points[k] for k in ms]))


def size_exponent(solver: str = "lbfgs") -> float:
    """p in time ~ N^p, least squares in log-log over the presets' mean measured times."""
    n = [PRESET_N[p] for p in MEASURED]
    t = [np.mean(list(MEASURED[p][solver].values())) for p in MEASURED]
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def run_seconds(spec) -> float:
    """Estimated CPU seconds of one compaction (see the module docstring for how)."""
    comp = spec.compaction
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
    rho_max = float(comp.get("rho_max", REFERENCE_RHO))
    if rho_max <= ONSET_RHO:
        seconds *= 0.05
    else:
        seconds *= 0.5 + 0.5 * math.log(rho_max / ONSET_RHO) / math.log(REFERENCE_RHO / ONSET_RHO)
    strain = float(comp.get("strain_increment", REFERENCE_STRAIN))
    seconds *= math.log1p(-REFERENCE_STRAIN) / math.log1p(-strain)
    jamming = float(comp.get("jamming_increment", 0.0))
    if jamming > 0:
        extra = _at_m(SCHEDULE_EXTRA_6K, spec.m) * (n / PRESET_N["6k"]) ** size_exponent(table_solver)
        seconds += extra * SCHEDULE_REFERENCE_INCREMENT / jamming * (1.0 if rho_max > ONSET_RHO else 0.5)
    return seconds


def schedule_unmeasured(spec) -> bool:
    """Whether a run takes the jamming schedule on a bed larger than SCHEDULE_MEASURED_N, where the schedule's
    extrapolated cost is low (studies/performance.md): its estimate is a lower bound."""
    return float(spec.compaction.get("jamming_increment", 0.0)) > 0 and spec.bed["n"] > SCHEDULE_MEASURED_N


def estimate(specs, workers: int) -> dict:
    per_run = [run_seconds(s) for s in specs]
    total = float(sum(per_run))
    # Runs are whole: the wall time is at least the longest run, and at least the total spread over the workers.
    wall = max(total / max(workers, 1), max(per_run, default=0.0))
    return {"runs": len(per_run), "cpu_seconds": total, "workers": workers, "wall_seconds": wall,
            "per_run": per_run, "unmeasured": sum(schedule_unmeasured(s) for s in specs)}


def describe(est: dict) -> str:
    text = (f"estimated cost: {est['runs']} run(s), {_hms(est['cpu_seconds'])} CPU, ~{_hms(est['wall_seconds'])} "
            f"wall on {est['workers']} worker(s) (compaction only, from studies/performance.md and "
            f"studies/solver_onset.md; crude, see "
            f"compacta/campaign/cost.py)")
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
