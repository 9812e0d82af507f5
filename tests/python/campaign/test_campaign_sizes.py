"""The beds side by side (compacta.campaign.sizes) on a made-up summary whose numbers are worked by hand: each
bed's mean, the pooled seed spread, z of each step up in D/2R and the mean over m."""
import math

import pytest

from compacta.campaign import sizes

STATISTICS = {"onset": 0.61, "rho_c": 0.612, "Z_c": 5.0, "theta": 0.5, "K": 1e9, "K_over_kappa": 0.3}


def _run(bed, m, seed, beta, crystalline=0.8, alpha=2.0):
    name = f"{bed}-m{m}-seed{seed}"
    row = {"name": name, "bed": bed, "m": m, "seed": seed, "state": "done", "beta": {"value": beta}}
    row.update({key: {"value": value} for key, value in STATISTICS.items()})
    row["onset"] = {"last_unjammed_rho": STATISTICS["onset"]}
    curve = {"name": name, "structure": [{"rho": 0.62, "crystalline_fraction_bulk": 0.0},
                                         {"rho": 0.95, "crystalline_fraction_bulk": crystalline}]}
    state = {"rho": 0.95, "forces_pp": {"alpha": {"value": alpha}}}
    return row, curve, {"name": name, "m": m, "seed": seed, "states": [state, state]}


def _summary(runs):
    summary = {"runs": [], "curves": {}, "states": {}}
    for row, curve, states in runs:
        summary["runs"].append(row)
        summary["curves"].setdefault(row["bed"], []).append(curve)
        summary["states"].setdefault(row["bed"], []).append(states)
    return summary


SIZES = {"small": 20.0, "large": 30.0, "lonely": 10.0}


@pytest.fixture
def summary():
    runs = [_run("small", 1, seed, beta, crystalline=c) for seed, beta, c in ((1, 1.70, 0.7), (2, 1.72, 0.8),
                                                                              (3, 1.74, 0.9))]
    runs += [_run("small", 2, 1, 1.50), _run("large", 1, 1, 1.80, crystalline=0.8), _run("large", 2, 1, 1.60),
             _run("lonely", 3, 1, 1.4)]
    pending = dict(_run("large", 3, 1, 9.9)[0], state="pending")
    out = _summary(runs)
    out["runs"].append(pending)                 # not done: not compared
    return out


def test_beds_are_compared_at_the_m_they_share(summary):
    comparison = sizes.compare(summary, SIZES)
    assert [b["bed"] for b in comparison["beds"]] == ["small", "large"]      # lonely shares no m
    assert [entry["m"] for entry in comparison["by_m"]] == [1, 2]
    first = comparison["by_m"][0]
    assert first["beds"]["small"]["beta"] == {"mean": pytest.approx(1.72), "n": 3}
    assert comparison["pooled_seed_std"]["beta"] == pytest.approx(0.02)
    assert comparison["pooled_seed_std"]["crystalline_final"] == pytest.approx(0.1)
    z1 = 0.08 / (0.02 * math.sqrt(1 + 1 / 3))
    z2 = 0.10 / (0.02 * math.sqrt(2))
    assert first["pairs"][0]["beta"]["z"] == pytest.approx(z1)
    assert comparison["by_m"][1]["pairs"][0]["beta"]["z"] == pytest.approx(z2)
    assert first["pairs"][0]["crystalline_final"]["z"] == pytest.approx(0.0, abs=1e-12)
    assert first["pairs"][0]["theta"]["z"] is None                 # the seeds agree exactly: no scale
    overall = comparison["overall"][0]
    assert (overall["from"], overall["to"], overall["m_count"]) == ("small", "large", 2)
    assert overall["beta"]["mean_z"] == pytest.approx((z1 + z2) / 2)
    assert (overall["beta"]["min_z"], overall["beta"]["max_z"]) == (pytest.approx(z1), pytest.approx(z2))
    assert overall["theta"] is None


def test_the_table_shows_values_and_z(summary):
    lines = sizes.size_table(sizes.compare(summary, SIZES))
    assert "| β | 1 | 1.72 (3 seeds) | 1.8 | small→large +3.5 |" in lines
    assert "| θ | 1 | 0.5 (3 seeds) | 0.5 | small→large – |" in lines
    assert any(line.startswith("| β | +3.5 [+3.5, +3.5] (2) |") for line in lines)
    assert lines[0].startswith("The beds side by side (D/2R: small 20.0, large 30.0)")


def test_one_bed_has_nothing_to_compare(summary):
    summary["runs"] = [row for row in summary["runs"] if row["bed"] == "small"]
    assert sizes.compare(summary, SIZES) is None
    assert sizes.size_table(None) == []


def test_the_figure_is_drawn_when_beds_share_an_m(summary, tmp_path):
    from compacta.campaign.size_figures import sizes_vs_wall_share
    summary["sizes"] = sizes.compare(summary, SIZES)
    assert sizes_vs_wall_share(summary, tmp_path / "sizes.png")
    assert (tmp_path / "sizes.png").stat().st_size > 10_000
    assert not sizes_vs_wall_share({"runs": []}, tmp_path / "none.png") and not (tmp_path / "none.png").exists()
