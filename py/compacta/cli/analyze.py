"""`compacta analyze RUN.h5 --json OUT.json --plots DIR`: the statistics of doc/statistics.md.

dispatch.py registers it with add_parser(subparsers); `python -m compacta.cli.analyze` runs it alone.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

from .. import validation
from ..progress import progress
from ..recording import RecordingError
from .options import add_command, run_alone


def _states(text: str):
    if text in ("auto", "all"):
        return text
    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--states: 'auto', 'all' or comma-separated record indices, got {text!r}")


def _pressure_window(text: str):
    """'LOW,HIGH' in Pa, either end empty for open: the Heckel and Kawakita fits' window."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        low, high = (float(v) if v.strip() else None for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--equation-range: 'LOW,HIGH' in Pa (either may be empty), got {text!r}")
    for end in (low, high):
        if end is not None and not (end >= 0.0 and end < float("inf")):
            raise argparse.ArgumentTypeError(f"--equation-range: ends must be finite and >= 0 Pa, got {text!r}")
    if low is not None and high is not None and not low < high:
        raise argparse.ArgumentTypeError(f"--equation-range: LOW must lie below HIGH, got {text!r}")
    return low, high


def configure(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    parser.add_argument("recording", metavar="RUN.h5", help="a compacta recording")
    parser.add_argument("--json", metavar="OUT.json", help="write the statistics here (schema in doc/statistics.md)")
    parser.add_argument("--plots", metavar="DIR", help="write PNG figures into this directory")
    parser.add_argument("--eps-tol", type=float, default=5e-5,
                        help="a contact is non-zero when gamma/(2R) exceeds this (default 5e-5)")
    parser.add_argument("--gap", type=float, default=4.0,
                        help="bulk particles are at least this many radii from every wall (default 4)")
    parser.add_argument("--rho-c", choices=("jamming", "free"), default="jamming",
                        help="pressure fit at the jamming fit's rho_c (default) or with rho_c free")
    parser.add_argument("--pressure", choices=("upper", "lower", "die"), default="upper",
                        help="the pressure that is fitted (default: upper punch)")
    parser.add_argument("--jamming-z", choices=("all", "non_rattlers"), default="all",
                        help="coordination number of the jamming fit (default: all bulk particles)")
    parser.add_argument("--states", type=_states, default="auto",
                        help="records for distributions and fabric: auto (8 loaded states), all, or e.g. 5,10,-1")
    parser.add_argument("--bins", type=int, default=18, help="bins in |cos theta| for the fabric fits (default 18)")
    parser.add_argument("--structure-neighbours", choices=("cutoff", "contacts"), default="cutoff",
                        help="bonds of the bond-order statistics: pairs closer than --cutoff (R_i + R_j) "
                             "(default) or the non-zero contacts")
    parser.add_argument("--cutoff", type=float, default=1.2,
                        help="neighbour cutoff in units of R_i + R_j (default 1.2)")
    parser.add_argument("--equation-range", type=_pressure_window, default=None, metavar="LOW,HIGH",
                        help="pressure window [Pa] of the Heckel, Kawakita and Cooper-Eaton fits, e.g. 1e8,5e9 or 1e8, "
                             "(default: every loaded state)")
    parser.add_argument("--state-figures", type=int, default=4,
                        help="draw per-state figures for at most this many of the states (default 4)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=main)
    return parser


def add_parser(subparsers):
    return add_command(subparsers, "analyze", "microstructure statistics and fits of a recording", __doc__,
                       configure)


def main(args) -> int:
    from .. import analysis, stats  # heavy: scipy is imported only when the command runs
    failure = _bad_arguments(args)
    if failure:
        print(f"compacta analyze: error: {failure}", file=sys.stderr)
        return 2
    started = time.perf_counter()
    try:
        with progress("analyze", "unit", getattr(args, "quiet", False)) as tick:
            result = analysis.analyze(args.recording, eps_tol=args.eps_tol, gap_in_radii=args.gap,
                                      rho_c_mode=args.rho_c, states=args.states, pressure=args.pressure,
                                      jamming_z=args.jamming_z, bins=args.bins,
                                      structure_neighbours=args.structure_neighbours, cutoff=args.cutoff,
                                      equation_range=args.equation_range, progress=tick)
    except (RecordingError, ValueError) as err:
        print(f"compacta analyze: error: {err}", file=sys.stderr)
        return 2
    if args.json:
        with open(args.json, "w") as out:
            json.dump(result.json, out, indent=1, allow_nan=False)
    paths = stats.write_plots(result, args.plots, args.state_figures) if args.plots else []
    j = result.json
    print(_summary(j, time.perf_counter() - started, len(paths)))
    return 0


MARK = {"ok": "", "doubtful": " (?)", "unreliable": " (!)"}   # next to every number: reliability.py's verdict


def _fmt(entry):
    """value [low, high] and its reliability mark; an end at a model constraint is marked "(at bound)", an
    end the data do not bound "?", and a parameter the data do not determine says so instead of an interval."""
    if entry is None:
        return "n/a"
    show = lambda v: "?" if v is None else f"{v:.4g}"  # noqa: E731
    mark = MARK[entry.get("reliability", "ok")]
    if entry.get("identifiable") is False:
        return f"{show(entry['value'])} (not identifiable){mark}"
    low, high = entry["ci95"]
    at_low, at_high = entry.get("ci95_at_bound", [False, False])
    ends = [show(low) + (" (at bound)" if at_low else ""), show(high) + (" (at bound)" if at_high else "")]
    return f"{show(entry['value'])} [{ends[0]}, {ends[1]}]{mark}"


def _warning_lines(fit: dict, names) -> list:
    """The reasons behind the marks of a fit, each once: "(!)" unreliable, "(?)" doubtful."""
    lines, seen = [], set()
    for name in names:
        entry = fit.get(name)
        if not isinstance(entry, dict):
            continue
        for text in entry.get("warnings", []):
            fit_level = text in fit.get("warnings", [])
            key = text if fit_level else (name, text)
            if key in seen:
                continue
            seen.add(key)
            mark = MARK[fit.get("reliability", "ok") if fit_level else entry.get("reliability", "ok")].strip()
            lines.append(f"    {mark or 'note'} {'' if fit_level else name + ': '}{text}")
    for text in fit.get("warnings", []):
        if text not in seen and not fit.get("error"):
            seen.add(text)
            lines.append(f"    note {text}")
    return lines


def _percent(value):
    return "n/a" if value is None else f"{100 * value:.0f} %"


def trust_lines(j) -> list:
    """What the run supports, in plain words: the reliability marks summed up (doc/statistics.md)."""
    from ..stats import reliability  # heavy: compacta.stats imports scipy
    steps, out = j["steps"], ["  what this run supports ((!) unreliable, (?) doubtful; doc/statistics.md):"]
    loaded = [k for k, flag in enumerate(steps["loaded"]) if flag]
    out.append("    - the compaction curve (rho, sigma) and the onset bracket are measurements, not fits: use them.")
    bulk = [steps["n_bulk"][k] for k in loaded]
    if bulk:
        enough = sum(n >= reliability.MIN_BULK for n in bulk)
        out.append(f"    - bulk Z(rho): {enough} of {len(bulk)} loaded states have at least {reliability.MIN_BULK} bulk "
                   f"particles (this run: {min(bulk)} to {max(bulk)})"
                   + ("." if enough == len(bulk) else "; the others' Z is a small-sample mean (JSON steps.Z_reliable)."))
    for name, fit in (("jamming fit (rho_c, Z_c, Z_0, theta)", j["jamming"]), ("pressure fit (K, beta)", j["pressure"])):
        level = fit.get("reliability", "unreliable")
        why = "; ".join(fit.get("warnings", [])) or ("every interval inside its physical bounds"
                                                     if level == "ok" else "see the marked parameters")
        verdict = {"ok": "can be used", "doubtful": "use with care", "unreliable": "do not use"}[level]
        out.append(f"    - {name}: {verdict}: {why}.")
    counts = {what: {level: 0 for level in reliability.LEVELS} for what in ("forces", "radii")}
    for what in counts:
        for state in j[what]["states"]:
            for kind in ("pp", "pp_near_wall", "pw"):
                if kind in state:
                    counts[what][state[kind].get("reliability", "unreliable")] += 1
    for what, c in counts.items():
        total = sum(c.values())
        if total:
            text = (f"    - {what} distributions: {c['ok']} of {total} fits (states x regions) have every parameter "
                    f"determined and inside its bounds")
            if c["unreliable"] > total / 2 and what == "radii":
                limits = [state[kind]["limit"] for state in j["radii"]["states"] for kind in ("pp", "pp_near_wall", "pw")
                          if kind in state and "limit" in state[kind]]
                usable = sum(limit.get("reliability") == "ok" for limit in limits)
                text += ("; one state does not determine the four-parameter radius form (its likelihood is flat "
                         "along a_0 -> -inf, lambda -> 0, with thousands of contacts too): read the histograms "
                         "and the KS verdicts (--plots), not its parameters. Where it is not determined, its "
                         f"limit u^e exp(-k u) (u = (a/a_av)^3: gamma and k) is fitted instead: {usable} of "
                         f"{len(limits)} such fits describe the data with both parameters fixed (JSON "
                         "radii.states[].<region>.limit).")
            elif c["unreliable"] > total / 2:
                text += "; most are not identifiable or do not describe their data (the list above)."
            out.append(text + ("." if not text.endswith(".") else ""))
    return out


def _fit_notes(j) -> list:
    """The per-state fits that do not describe their data (KS) or have parameters the data do not fix."""
    notes = []
    for what in ("forces", "radii"):
        for state in j[what]["states"]:
            for kind in ("pp", "pp_near_wall", "pw"):
                fit = state.get(kind, {})
                if "error" in fit:
                    continue
                gof = fit.get("goodness_of_fit", {})
                if gof.get("describes_data") is False:
                    notes.append(f"record {state['record']} {what} {kind}: does not describe its data "
                                 f"(KS D = {gof['ks_statistic']:.3g}, p = {gof['ks_p_value']:.2g})")
                lost = [name for name, e in fit.items() if isinstance(e, dict) and e.get("identifiable") is False]
                if lost:
                    notes.append(f"record {state['record']} {what} {kind}: not identifiable: {', '.join(lost)}")
    return notes


def _summary(j, seconds, n_figures) -> str:
    lines = [f"{j['source']['path']}: {j['source']['records']} records, {len(j['settings']['states'])} states analysed"]
    jam, pr = j["jamming"], j["pressure"]
    if "error" in jam:
        lines.append(f"  jamming fit: {jam['error']}")
    else:
        lines.append("  jamming: " + ", ".join(f"{n} = {_fmt(jam[n])}" for n in ("rho_c", "Z_c", "Z_0", "theta")))
        lines.extend(_warning_lines(jam, ("rho_c", "Z_c", "Z_0", "theta")))
    onset = jam.get("onset", {})
    if onset.get("width") is not None:
        lines.append(f"  onset: between rho = {onset['last_unjammed_rho']:.4f} (last unjammed) and "
                     f"{onset['first_loaded_rho']:.4f} (first loaded), a bracket of {onset['width']:.2g}")
    network = jam.get("network_at_onset")
    if network and network.get("Z") is not None:
        ratio = network.get("isostatic_ratio")
        lines.append(f"  force network at the first loaded state (contacts above {network['eps']:g}, rattlers "
                     f"removed): bulk Z = {network['Z']:.3f}, N_c/3N_nr = "
                     f"{'-' if ratio is None else f'{ratio:.3f}'} (isostatic: 6 and 1)")
    if "error" in pr:
        lines.append(f"  pressure fit: {pr['error']}")
    else:
        lines.append(f"  pressure: K = {_fmt(pr['K'])} Pa, beta = {_fmt(pr['beta'])}")
        lines.extend(_warning_lines(pr, ("K", "beta")))
    lines.extend(_equation_lines(j.get("compaction_equations", {})))
    structure = j.get("structure", {}).get("states", [])
    if structure:
        lines.append("  structure (neighbours: {}; crystalline: >= {} solid bonds of d6 > {}; layered bonds: "
                     "isotropic {}):".format(j["structure"]["neighbour_rule"], j["structure"]["min_solid_bonds"],
                                             j["structure"]["solid_threshold"],
                                             _percent(structure[0].get("layered_bonds", {}).get("isotropic"))))
        lines.append("    record    rho   crystalline bulk / near-wall   layered bonds   qbar6   "
                     "layering contrast punch low / up / die wall (noise)")
        for s in structure:
            lay = s.get("layering", {})
            contrast = " / ".join("n/a" if lay.get(w, {}).get("contrast") is None else f"{lay[w]['contrast']:.2f}"
                                  for w in ("lower_punch", "upper_punch", "die_wall"))
            noise = lay.get("die_wall", {}).get("noise")
            lines.append(f"    {s['record']:6d}  {s['rho']:.4f}   {_percent(s['crystalline_fraction_bulk']):>9} / "
                         f"{_percent(s['crystalline_fraction_wall']):<9}         "
                         f"{_percent(s['layered_bond_fraction']):>6}"
                         f"      {'n/a' if s['q6bar_mean'] is None else format(s['q6bar_mean'], '.3f')}   "
                         f"{contrast} ({'n/a' if noise is None else f'{noise:.2f}'})")
    lines.extend(_laguerre_lines(j))
    notes = _fit_notes(j)
    if notes:
        lines.append(f"  distribution fits flagged ({len(notes)}):")
        lines.extend("    " + n for n in notes)
    lines.extend(trust_lines(j))
    lines.append(f"  {n_figures} figures, {seconds:.1f} s")
    return "\n".join(lines)


def _equation_lines(equations: dict) -> list:
    """Heckel, Kawakita and Cooper-Eaton: parameters with intervals, the window fitted and R^2 (of the linear form
    for the first two)."""
    lines = []
    for name, title, shown in (("heckel", "Heckel", (("P_y", "Pa"), ("A", ""), ("D_A", ""), ("D_B", ""))),
                               ("kawakita", "Kawakita", (("a", ""), ("P_K", "Pa"))),
                               ("cooper_eaton", "Cooper-Eaton", (("a_1", ""), ("k_1", "Pa"), ("a_2", ""),
                                                                 ("k_2", "Pa"), ("a_sum", "")))):
        fit = equations.get(name)
        if fit is None:
            continue
        if "error" in fit:
            lines.append(f"  {title}: {fit['error']}")
            continue
        window, r2 = fit["fit"]["pressure_range"], fit["fit"]["r_squared"]
        values = ", ".join(f"{n} = {_fmt(fit[n])}{' ' + unit if unit else ''}" for n, unit in shown if n in fit)
        lines.append(f"  {title}: {values}; {fit['fit']['points']} states, P {window[0]:.3g} to {window[1]:.3g} Pa, "
                     f"R^2 = {'n/a' if r2 is None else format(r2, '.4f')}")
        lines.extend(f"    note {text}" for text in fit.get("warnings", []))
    return lines


def _laguerre_lines(j) -> list:
    """One row per analysed state: local density, cell-volume k, pore size and the local law's violators."""
    from ..stats import laguerre  # pulls in scipy
    states = j.get("laguerre", {}).get("states", [])
    if not states:
        return []
    lines = ["  Laguerre cells (local density = sphere in cell / cell; violating: V_sphere > V_cell):",
             "    record    rho   solid   local density bulk / near-wall   zones: rho bulk / wall (bulk share)   "
             "k bulk, v_min fitted (KS D)   pore hole r/R median   violating"]
    show = lambda v, f: "n/a" if v is None else format(v, f)  # noqa: E731
    for s in map(laguerre.headline, states):
        if "error" in s:
            lines.append(f"    {s['record']:6d}  {s['rho']:.4f}   cells not made: {s['error']}")
            continue
        k = f"{show(s['k_free_v_min'], '.3g')} ({show(s['k_free_v_min_ks'], '.2g')})"
        lines.append(f"    {s['record']:6d}  {s['rho']:.4f}  {show(s['solid_fraction'], '.4f')}   "
                     f"{show(s['local_density_bulk'], '.4f')} / {show(s['local_density_near_wall'], '.4f')}"
                     f"                {show(s['bulk_density'], '.4f')} / {show(s['wall_density'], '.4f')} "
                     f"({show(s['bulk_share'], '.3f')})         {k:<29} {show(s['pore_hole_median_over_R'], '.3f'):>8}"
                     f"              {_percent(s['violating_fraction'])}")
    return lines


def _bad_arguments(args):
    """The first problem with the options or the paths, checked before the analysis (which can take minutes),
    or None."""
    try:
        validation.analysis_options(args)
        validation.input_file(args.recording, "recording")
        if args.json:
            validation.output_path(args.json, "--json", inputs=[args.recording])
        if args.plots:
            validation.output_folder(args.plots, "--plots")
    except ValueError as err:
        return str(err)
    return None


if __name__ == "__main__":
    run_alone("compacta analyze", configure, main)
