"""When a statistic means nothing: the rules of doc/statistics.md, "What a number can be trusted for",
applied to the analysis JSON after the fits.

Every fitted parameter of the jamming, pressure, distribution and fabric fits gets
`"reliability": "ok" | "doubtful" | "unreliable", "warnings": [plain-text reasons]`,
and every fit the worst of its parameters and its own reasons. The rules:

- too few bulk particles: a fit over bulk means (the jamming fit of Z) needs at least MIN_BULK bulk particles
  in its median state, else every parameter of it is unreliable. The standard error of one state's bulk
  mean Z is sd(Z_i) / sqrt(n_bulk), and sd(Z_i) is 1.0 to 1.6 contacts in loaded states: 100 particles give
  0.1 to 0.16, 30 give 0.2 to 0.3 (a 300-sphere bed), as large as the Z - Z_c being fitted near jamming.
- an interval crossing a physical bound (PHYSICAL_BOUNDS: a coordination or prefactor below 0, rho_c outside
  (0, 1), a peak location a_0 below 0, a fabric coefficient outside the range of a non-negative density):
  unreliable. The data do not hold the parameter to physical values.
- a parameter not identifiable (distributions.py): unreliable.
- a distribution fit that does not describe its data (KS p < 0.01): every parameter unreliable.
- an interval end that stopped at a constraint of the model (ci95_at_bound): doubtful (the interval may be
  wider than shown); not for rho_c, whose constraints are the onset bracket the recording measured.
- a pressure fit at the jamming fit's rho_c inherits the jamming rho_c's reliability, as doubtful at worst
  better than it (K and beta are conditional on that rho_c).
- a run whose density falls after its peak (springback, a punch backing off): the jamming and pressure fits
  use the loading branch only (analysis.py) and say so in "branch"; that is a note, not a downgrade.
"""
from __future__ import annotations

import numpy as np

MIN_BULK = 100
LEVELS = ("ok", "doubtful", "unreliable")

# name -> (low, high): values outside are unphysical (None: unbounded). Fabric: a_l0 = (2l+1) <P_l(x)> for
# x = |cos theta| in [0, 1], so it lies within (2l+1) [min P_l on [0, 1], 1] for any non-negative density.
PHYSICAL_BOUNDS = {
    "rho_c": (0.0, 1.0), "Z_c": (0.0, None), "Z_0": (0.0, None), "theta": (0.0, None),
    "K": (0.0, None), "K_over_kappa": (0.0, None), "beta": (0.0, None),
    "a_0": (0.0, None), "f_0": (0.0, None), "lambda": (0.0, None), "alpha": (0.0, None), "k": (0.0, None),
    "a20": (-2.5, 5.0), "a40": (-27.0 / 7.0, 9.0), "a60": (-5.391755984471727, 13.0),
}
BOUND_TEXT = {"rho_c": "0 < rho_c < 1", "Z_c": "Z_c >= 0", "Z_0": "Z_0 >= 0", "theta": "theta > 0", "K": "K > 0",
              "K_over_kappa": "K/kappa > 0", "beta": "beta > 0",
              "a_0": "a_0 >= 0 (the peak of P(a) lies at a > 0)", "f_0": "f_0 >= 0", "lambda": "lambda > 0",
              "alpha": "alpha > 0", "k": "k > 0", "a20": "-2.5 <= a20 <= 5", "a40": "-3.86 <= a40 <= 9",
              "a60": "-5.39 <= a60 <= 13"}


def _worse(a: str, b: str) -> str:
    return a if LEVELS.index(a) >= LEVELS.index(b) else b


def crosses_bound(name: str, entry: dict) -> bool:
    """The value or an end of the 95 % interval lies outside the parameter's physical range."""
    if name not in PHYSICAL_BOUNDS:
        return False
    low, high = PHYSICAL_BOUNDS[name]
    values = [entry.get("value"), *(entry.get("ci95") or [])]
    for v in values:
        if v is None:
            continue
        if (low is not None and v < low) or (high is not None and v > high):
            return True
    return False


def assess_parameter(name: str, entry: dict, inherited: list = ()) -> str:
    """Marks one parameter entry ({value, ci95, ...}) in place; returns its level. inherited: (level,
    reason) pairs from its fit."""
    level, warnings = "ok", []
    if entry.get("identifiable") is False:
        level = "unreliable"
        warnings.append(f"not identifiable: {entry.get('not_identifiable', 'the data do not determine it')}")
    elif crosses_bound(name, entry):
        level = "unreliable"
        low, high = entry.get("ci95") or [None, None]
        shown = ", ".join("?" if v is None else f"{v:.3g}" for v in (low, high))
        warnings.append(f"interval [{shown}] crosses the physical bound {BOUND_TEXT.get(name, name)}: the data do "
                        "not hold it to physical values")
    elif any(entry.get("ci95_at_bound", [])) and name != "rho_c":
        # (rho_c's constraints are data: the bed was seen unjammed below, and loaded at, the ends it stops at)
        level = "doubtful"
        warnings.append("an interval end stopped at a constraint of the model: the interval may be wider")
    for inherited_level, reason in inherited:
        level = _worse(level, inherited_level)
        warnings.append(reason)
    entry["reliability"] = level
    entry["warnings"] = warnings
    return level


def _assess_fit(fit: dict, names, reasons: list) -> str:
    """Marks the parameters `names` of a fit dict and the fit itself; reasons: fit-level (level, text)."""
    if "error" in fit:
        fit["reliability"] = "unreliable"
        fit["warnings"] = [fit["error"]]
        return "unreliable"
    level = "ok"
    for name in names:
        if isinstance(fit.get(name), dict) and "value" in fit[name]:
            level = _worse(level, assess_parameter(name, fit[name], reasons))
    for fit_level, _ in reasons:
        level = _worse(level, fit_level)
    fit["reliability"] = level
    fit["warnings"] = [text for _, text in reasons]
    return level


def _bulk_reason(j: dict, jamming_records) -> list:
    n_bulk = np.asarray(j["steps"]["n_bulk"], float)
    if len(jamming_records) == 0:
        return []
    median = float(np.median(n_bulk[jamming_records]))
    if median >= MIN_BULK:
        return []
    return [("unreliable", f"too few bulk particles: {median:.0f} in the median fitted state (fewer than "
                           f"{MIN_BULK}), so each state's bulk Z has a standard error of about "
                           f"{1.3 / np.sqrt(max(median, 1)):.2f}; a larger bed or a smaller --gap gives more")]


def mark(j: dict, fitted_records) -> dict:
    """Marks the analysis JSON j in place (and returns it). fitted_records: the records the jamming and
    pressure fits used."""
    steps = j["steps"]
    steps["Z_reliable"] = [int(n) >= MIN_BULK for n in steps["n_bulk"]]
    branch_reason = []
    branch = j.get("branch", {})
    if branch.get("unloading_records"):
        branch_reason = [("ok", f"fitted on the loading branch only (records 0..{branch['peak_record']}); the "
                                f"{branch['unloading_records']} records after the density peak are not fitted")]
    jam = j["jamming"]
    jam_reasons = _bulk_reason(j, np.asarray(fitted_records, int)) + branch_reason
    jam_level = _assess_fit(jam, ("rho_c", "Z_c", "Z_0", "theta"), jam_reasons)
    pr = j["pressure"]
    pr_reasons = list(branch_reason)
    if pr.get("rho_c_mode") == "jamming" and "error" not in pr and "error" not in jam:
        rho_c_level = jam["rho_c"]["reliability"]
        if rho_c_level != "ok":
            pr_reasons.append(("doubtful", f"at the jamming fit's rho_c, which is {rho_c_level}: K and beta are "
                                           "conditional on it"))
    _assess_fit(pr, ("rho_c", "K", "beta", "K_over_kappa"), pr_reasons)
    for what in ("forces", "radii"):
        for state in j[what]["states"]:
            for kind in ("pp", "pp_near_wall", "pw"):
                fit = state.get(kind)
                if fit is None:
                    continue
                reasons = []
                gof = fit.get("goodness_of_fit", {})
                if gof.get("describes_data") is False:
                    reasons.append(("unreliable", f"the fitted form does not describe the data (KS p = "
                                                  f"{gof.get('ks_p_value', float('nan')):.2g})"))
                names = [n for n, e in fit.items() if isinstance(e, dict) and "value" in e]
                _assess_fit(fit, names, reasons)
                if "limit" in fit:                      # the radius form's two-parameter limit
                    limit = fit["limit"]
                    misfit = [] if limit["goodness_of_fit"]["describes_data"] else [
                        ("unreliable", f"the limit form does not describe the data (KS p = "
                                       f"{limit['goodness_of_fit']['ks_p_value']:.2g})")]
                    _assess_fit(limit, ("gamma", "k"), misfit)
                for name, e in fit.get("derived", {}).items():
                    if isinstance(e, dict) and "value" in e:
                        assess_parameter(name, e)
    for state in j["fabric"]["states"]:
        _mark_fabric(state)
    j["reliability"] = {"rules": "doc/statistics.md, 'What a number can be trusted for'", "min_bulk": MIN_BULK,
                        "physical_bounds": {k: list(v) for k, v in PHYSICAL_BOUNDS.items()},
                        "jamming": jam_level, "pressure": pr["reliability"]}
    return j


def _mark_fabric(node):
    """Every a_l0 estimate in a fabric summary (nested dicts)."""
    if not isinstance(node, dict):
        return
    for key, value in node.items():
        if isinstance(value, dict) and "value" in value and "ci95" in value:
            assess_parameter(key, value)
        else:
            _mark_fabric(value)


