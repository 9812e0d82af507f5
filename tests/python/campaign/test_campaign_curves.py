"""The report's per-run curves, the seed-to-seed spread and the figures drawn from them, on synthetic analyses
(no compaction): two seeds at m = 1 and one at m = 5."""
import math

import pytest

from compacta.campaign import curve_figures, figures
from compacta.campaign.curves import headline, run_curve, seed_spread, spread_table, states_table


def analysis(rho_c, beta, crystalline, peak=5):
    rho = [0.55, 0.60, rho_c, rho_c + 0.01, rho_c + 0.05, rho_c + 0.1, rho_c + 0.05]  # the last: unloading
    sigma = [0.0, 0.0, 1e3] + [1e9 * (r - rho_c) ** beta for r in rho[3:]]
    return {"steps": {"record": list(range(len(rho))), "rho": rho, "sigma_upper": sigma,
                      "Z": [0, 0, 6.0, 6.5, 7.5, 8.5, 7.5], "loaded": [False, False] + [True] * 5},
            "branch": {"peak_record": peak},
            "pressure": {"sigma": "sigma_upper"},
            "jamming": {"rho_c": {"value": rho_c, "ci95": [rho_c - 1e-3, rho_c]}},
            "compaction_equations": {"initial_density": 0.5},
            "structure": {"states": [{"rho": rho_c, "crystalline_fraction_bulk": 0.01},
                                     {"rho": rho_c + 0.1, "crystalline_fraction_bulk": crystalline}]},
            "laguerre": {"states": [{"rho": rho_c, "zones": {"bulk_share": 0.5, "bulk_density": rho_c + 0.02,
                                                             "wall_density": rho_c - 0.02}},
                                    {"rho": rho_c + 0.1, "zones": {"bulk_share": 0.4, "bulk_density": 0.9,
                                                                   "wall_density": 0.8}},
                                    {"rho": 0.99, "error": "cells not made"}]}}


def row(name, m, seed, rho_c, beta, theta):
    estimate = lambda v: {"value": v, "ci95": [0.9 * v, 1.1 * v]}  # noqa: E731
    return {"name": name, "bed": "tiny", "m": m, "seed": seed, "state": "done",
            "onset": {"last_unjammed_rho": rho_c - 6e-4, "first_loaded_rho": rho_c, "width": 6e-4},
            "rho_c": estimate(rho_c), "Z_c": estimate(5.5), "theta": estimate(theta), "beta": estimate(beta),
            "K_over_kappa": estimate(0.3)}


@pytest.fixture()
def summary():
    runs = [(row("a", 1, 1, 0.612, 1.70, 0.50), analysis(0.612, 1.70, 0.60)),
            (row("b", 1, 2, 0.614, 1.74, 0.60), analysis(0.614, 1.74, 0.70)),
            (row("c", 5, 1, 0.611, 1.45, 0.55), analysis(0.611, 1.45, 0.40))]
    curves = {"tiny": [run_curve(r, a) for r, a in runs]}
    rows = [r for r, _ in runs] + [{"name": "d", "bed": "tiny", "m": 9, "seed": 1, "state": "failed"}]
    states = {"tiny": [{"name": r["name"], "m": r["m"], "seed": r["seed"], "states": [
        {"rho": 0.612, "forces_pp": {"alpha": {"value": 2.2, "ci95": [2.1, 2.3]}}},
        {"rho": 0.95, "forces_pp": {"alpha": {"value": 3.0, "ci95": [2.9, 3.1]}}}]} for r, _ in runs]}
    last = lambda a: a["structure"]["states"][-1]["crystalline_fraction_bulk"]  # noqa: E731
    structure = {r["name"]: {"bed": "tiny", "m": r["m"], "seed": r["seed"],
                             "structure": {"crystalline_fraction": last(a)}} for r, a in runs}
    return {"campaign": "tiny", "counts": {"done": 3, "failed": 1, "running": 0, "pending": 0}, "runs": rows,
            "fits": {}, "states": states, "curves": curves, "spread": seed_spread(rows, curves),
            "structure": structure}


def test_curve_is_the_loading_branch(summary):
    curve = summary["curves"]["tiny"][0]
    assert len(curve["rho"]) == 6                    # records 0..peak: the unloading record is left out
    assert curve["pressure"] == "sigma_upper" and curve["sigma"][3] == pytest.approx(1e9 * 0.01 ** 1.70)
    assert curve["rho_c"] == 0.612 and curve["initial_density"] == 0.5
    assert [s["crystalline_fraction_bulk"] for s in curve["structure"]] == [0.01, 0.60]
    assert [z["bulk_density"] for z in curve["zones"]] == [0.632, 0.9]    # a state without cells is left out


def test_the_zones_at_the_onset_are_those_of_the_first_loaded_state(summary):
    (entry,) = summary["spread"]
    assert entry["rho_bulk_onset"]["mean"] == pytest.approx(0.633) and entry["rho_bulk_onset"]["n"] == 2
    assert entry["rho_wall_onset"]["mean"] == pytest.approx(0.593)
    # no analysed state at the first loaded density: no value rather than another state's
    moved = {**row("a", 1, 1, 0.612, 1.7, 0.5), "onset": {"first_loaded_rho": 0.6125}}
    assert headline(moved, run_curve(moved, analysis(0.612, 1.7, 0.6)))["rho_bulk_onset"] is None


def test_spread_over_the_seeds_of_one_m(summary):
    (entry,) = summary["spread"]                     # only m = 1 has two seeds
    assert (entry["bed"], entry["m"], entry["seeds"]) == ("tiny", 1, [1, 2])
    beta = entry["beta"]
    assert beta["n"] == 2 and beta["mean"] == pytest.approx(1.72)
    assert beta["std"] == pytest.approx(0.04 / math.sqrt(2)) and beta["sem"] == pytest.approx(0.02)
    assert entry["onset"]["mean"] == pytest.approx(0.613 - 6e-4)
    assert entry["crystalline_final"]["mean"] == pytest.approx(0.65)
    table = "\n".join(spread_table(summary["spread"]))
    assert "| tiny | 1 | 1, 2 | " in table and "1.72 ± 0.02 (0.028)" in table


def test_no_spread_from_one_seed():
    rows = [row("a", 1, 1, 0.612, 1.7, 0.5)]
    assert seed_spread(rows, {"tiny": [run_curve(rows[0], analysis(0.612, 1.7, 0.6))]}) == []


def test_figures_are_drawn_with_two_seeds_at_one_m(summary, tmp_path):
    paths = curve_figures.write_for_bed(summary, tmp_path, "tiny")
    assert [p.name for p in paths] == ["curves_tiny.png", "compaction_equations_tiny.png", "crystalline_tiny.png",
                                       "distributions_vs_m_tiny.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
    # two seeds tie in m: the structure figure sorts its points by m alone
    assert figures.structure_vs_m(summary, tmp_path / "structure.png")


def test_states_table_gives_the_first_and_the_last_state(summary):
    lines = states_table(summary)
    rows = [line for line in lines if line.startswith("| tiny |")]
    assert len(rows) == 3                            # one per done run, ordered by m then seed
    cells = [c.strip() for c in rows[1].split("|")[1:-1]]
    assert cells[:5] == ["tiny", "1", "2", "0.6120", "0.9500"]
    assert cells[5] == "2.2" and cells[11] == "3"    # alpha of the pp forces at the first and at the last state
    assert cells[6] == "–"                           # the synthetic states have no wall forces
    assert cells[-2:] == ["0.01", "0.7"]             # the bulk crystalline fraction at both ends
