"""The campaign table, run identities, the cost estimate and the fits across m: no compactions here."""
import math

import numpy as np
import pytest

from compacta.campaign import CampaignError, cost, fits, identity, parse, runner, table

BASE = """
[campaign]
beds = ["6k"]
m = [1, 2]
"""


def test_grid_defaults_and_overrides():
    c = parse(BASE + """
seeds = [1, 2]
[compaction]
rho_max = 0.9
[[override]]
m = 2
compaction = { tol = 1e-6 }
[[run]]
bed = "6k"
m = 5
analysis = { auto_states = 3 }
""")
    assert [(r.bed["name"], r.m, r.bed["seed"]) for r in c.runs] == [
        ("6k", 1.0, 1), ("6k", 1.0, 2), ("6k", 2.0, 1), ("6k", 2.0, 2), ("6k", 5.0, 1)]
    assert c.runs[0].bed["n"] == 6512 and c.runs[0].compaction["rho_max"] == 0.9
    assert c.runs[0].compaction["tol"] == 1e-9 and c.runs[2].compaction["tol"] == 1e-6
    assert c.runs[4].analysis["auto_states"] == 3 and c.runs[0].analysis["auto_states"] == 8
    assert c.runs[4].compaction["rho_max"] == 0.9          # the table's [compaction] applies to [[run]] too


def test_table_defaults_are_the_codes():
    from compacta.compaction import CompactionSettings
    from compacta.laws import defaults
    from compacta.packing import default_seed
    run = parse(BASE).runs[0]
    assert run.law["kappa"] == defaults("storakers")["kappa"] and run.bed["seed"] == default_seed()
    assert run.compaction["strain_increment"] == CompactionSettings().strain_increment
    with pytest.raises(CampaignError, match="strain"):
        parse(BASE + "[compaction]\nstrain = 8e-3\n")


def test_identity_ignores_spelling_and_follows_settings():
    implicit = parse(BASE).runs[0]
    explicit = parse(BASE + "[compaction]\nstrain_increment = 1.6e-2\n").runs[0]
    changed = parse(BASE + "[compaction]\nstrain_increment = 8e-3\n").runs[0]
    assert identity.run_hash(implicit) == identity.run_hash(explicit)
    assert identity.run_hash(implicit) != identity.run_hash(changed)
    assert identity.run_name(implicit).startswith("6k-m1-seed1-")
    other_version = dict(identity.versions(), compacta="0.0.0")
    assert identity.run_hash(implicit, other_version) != identity.run_hash(implicit)
    # The analysis settings and schema decide the run hash, not the compaction hash that names the files.
    reanalysed = parse(BASE + "[analysis]\nbins = 12\n").runs[0]
    assert identity.run_hash(reanalysed) != identity.run_hash(implicit)
    assert identity.compaction_hash(reanalysed) == identity.compaction_hash(implicit)
    assert identity.run_name(reanalysed) == identity.run_name(implicit)
    other_schema = dict(identity.versions(), analysis_schema=-1)
    assert identity.compaction_hash(implicit, other_schema) == identity.compaction_hash(implicit)
    assert identity.compaction_hash(changed) != identity.compaction_hash(implicit)


@pytest.mark.parametrize("text, message", [
    ("[campaign]\nbeds = ['6k']\n", "needs 'm'"),
    (BASE + "[compaction]\nrho_mx = 0.9\n", "unknown key(s) rho_mx"),
    ("[campaign]\nbeds = ['7k']\nm = [1]\n", "unknown bed '7k'"),
    ("[campaign]\nbeds = ['6k']\nm = [0.5]\n", "numbers >= 1"),
    ("[campaign]\nbeds = ['6k']\nm = [1, 1]\n", "lists a value twice"),
    ("[campaign]\nbeds = ['x']\nm = [1]\n[bed.x]\nn = 10\nradius = 1e-4\n", "lacks die_diameter"),
    ("[campaign\n", "not valid TOML"),
    (BASE + "[compaction]\nrho_max = 'high'\n", "rho_max = 'high': expected a value like the default 0.85"),
    (BASE + "[analysis]\nauto_states = 2.5\n", "auto_states = 2.5"),
    (BASE + "[[run]]\nbed = '6k'\nm = 3\ncompaction = { double_ended = 1 }\n", "double_ended = 1"),
])
def test_bad_tables_are_named(text, message):
    with pytest.raises(CampaignError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse(text)


def test_the_same_compaction_twice_is_refused():
    for extra in ("", "analysis = { bins = 12 }\n"):     # a compaction is analysed once per campaign
        c = parse(BASE + "[[run]]\nbed = '6k'\nm = 1\n" + extra)
        with pytest.raises(CampaignError, match="same compaction twice"):
            runner.plan(c)


def test_restrict_keeps_identities():
    c = parse(BASE.replace('["6k"]', '["6k", "20k"]'))
    only = table.restrict(c, ["20k"])
    assert [r.bed["name"] for r in only.runs] == ["20k", "20k"]
    assert identity.run_hash(only.runs[0]) == identity.run_hash(c.runs[2])
    with pytest.raises(CampaignError, match="40k"):
        table.restrict(c, ["40k"])


def test_study_table_is_the_study():
    from pathlib import Path
    study = table.load(Path(__file__).parents[3] / "scenes" / "study_campaign.toml")
    # The 3 beds x 15 exponents at seed 1, and three more seeds on the 6k bed at m = 1, 3 and 10.
    assert len(study.runs) == 45 + 9
    assert sorted({r.m for r in study.runs}) == [1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17]
    seeds = {}
    for r in study.runs:
        seeds.setdefault((r.bed["name"], r.m), set()).add(r.bed["seed"])
    assert {key for key, s in seeds.items() if s != {1}} == {("6k", 1), ("6k", 3), ("6k", 10)}
    assert seeds["6k", 3] == {1, 2, 3, 4}
    assert {r.compaction["rho_max"] for r in study.runs} == {0.95}
    # The 40k rows take the uniform path, the others the default schedule (the table's override).
    uniform = {r.bed["name"] for r in study.runs if r.compaction.get("jamming_increment", 1e-3) == 0.0}
    assert uniform == {"40k"}


def test_cost_estimate_reproduces_the_measured_rows_and_scales():
    uniform = "[compaction]\nrho_max = 0.95\njamming_increment = 0.0\n"
    six = parse(BASE.replace("m = [1, 2]", "m = [1, 10]") + uniform).runs
    assert cost.run_seconds(six[0]) == pytest.approx(79.8)
    assert cost.run_seconds(six[1]) == pytest.approx(86.0)
    finer = parse(BASE + uniform + "strain_increment = 8e-3\n").runs[0]
    assert cost.run_seconds(finer) == pytest.approx(2 * 79.8, rel=0.01)
    # The default jamming schedule adds its measured extra on the 6k bed, twice that at half its increment.
    scheduled = parse(BASE + "[compaction]\nrho_max = 0.95\n").runs[0]
    assert cost.run_seconds(scheduled) == pytest.approx(79.8 + cost.SCHEDULE_EXTRA_6K[1])
    finer_schedule = parse(BASE + "[compaction]\nrho_max = 0.95\njamming_increment = 5e-4\n").runs[0]
    assert cost.run_seconds(finer_schedule) == pytest.approx(79.8 + 2 * cost.SCHEDULE_EXTRA_6K[1])
    at_10 = parse(BASE.replace("m = [1, 2]", "m = [10]") + "[compaction]\nrho_max = 0.95\n").runs[0]
    extra = cost.SCHEDULE_EXTRA_6K     # a line in m between its two ends, m = 1 and 17
    assert cost.run_seconds(at_10) == pytest.approx(86.0 + (extra[1] * 7 + extra[17] * 9) / 16)
    assert 1.5 < cost.size_exponent() < 2.5
    one, two = cost.estimate(six, workers=1), cost.estimate(six, workers=2)
    runs = [79.8 + cost.STEP_SECONDS * cost.steps(r) + cost.analysis_seconds(r) for r in six[:1]] + \
           [86.0 + cost.STEP_SECONDS * cost.steps(r) + cost.analysis_seconds(r) for r in six[1:]]
    assert one["per_run"] == pytest.approx(runs)
    assert one["cpu_seconds"] == pytest.approx(sum(runs) + cost.CLIENT_SECONDS + cost.WORKER_START_SECONDS)
    assert one["wall_seconds"] == pytest.approx(one["cpu_seconds"])
    assert two["wall_seconds"] == pytest.approx(runs[1] + two["overhead_seconds"] / 2)   # runs are not split
    # the uniform path to 0.95 from rho0 = 0.45: ln(0.95 / 0.45) / -ln(1 - 0.016) steps; 8 states analysed
    assert cost.steps(six[0]) == pytest.approx(np.log(0.95 / 0.45) / -np.log1p(-0.016))
    assert cost.analysis_seconds(six[0]) == pytest.approx(
        cost.steps(six[0]) * (2.4e-3 + 1.6e-7 * 6512) + 8 * (0.3 + 1.5e-4 * 6512))


def test_cost_estimate_calls_the_schedule_on_large_beds_a_lower_bound():
    # The schedule was run to the end on the 6k bed only: a 40k run on it has no measured cost.
    both = BASE.replace('beds = ["6k"]', 'beds = ["6k", "40k"]')
    scheduled = parse(both + "[compaction]\nrho_max = 0.95\n").runs
    assert [cost.schedule_unmeasured(r) for r in scheduled] == [False, False, True, True]
    text = cost.describe(cost.estimate(scheduled, workers=2))
    assert "a lower bound: 2 run(s)" in text and "jamming_increment = 0" in text
    uniform = parse(both + "[compaction]\nrho_max = 0.95\njamming_increment = 0.0\n").runs
    assert "lower bound" not in cost.describe(cost.estimate(uniform, workers=2))


def _rows(m_values, values, rel_sigma, key):
    rows = []
    for k, (m, v) in enumerate(zip(m_values, values)):
        half = 1.96 * rel_sigma * abs(v)
        rows.append({"name": f"r{k}", "m": m, key: {"value": v, "ci95": [v - half, v + half]}})
    return rows


def test_beta_fit_recovers_its_parameters():
    rng = np.random.default_rng(3)
    m = np.array([1, 1.5, 2, 3, 5, 8, 13, 17.0])
    truth = 1.2 + (2.0 - 1.2) / m
    noisy = truth * (1 + 0.01 * rng.standard_normal(m.size))
    fit = fits.fit_beta(_rows(m, noisy, 0.01, "beta") + [{"name": "open", "m": 4.0, "beta": None}])
    for name, value in (("beta_inf", 1.2), ("beta_1", 2.0)):
        low, high = fit[name]["ci95"]
        assert low < value < high and high - low < 0.2
    assert fit["excluded"] == ["open"] and fit["n_points"] == 8


def test_k_fit_recovers_its_parameters_in_log_space():
    m = np.array([1, 2, 4, 8, 16.0])
    truth = 0.05 ** (1 / m) * 3.0 ** (1 - 1 / m)
    wiggle = np.array([1.01, 0.99, 1.005, 0.995, 1.0])
    fit = fits.fit_k(_rows(m, truth * wiggle, 0.02, "K_over_kappa"), "K_over_kappa")
    assert fit["K_over_kappa_1"]["value"] == pytest.approx(0.05, rel=0.05)
    assert fit["K_over_kappa_inf"]["value"] == pytest.approx(3.0, rel=0.05)
    low, high = fit["K_over_kappa_inf"]["ci95"]
    assert low < 3.0 < high
    assert math.isclose(fits.k_curve(fit, [1.0], "K_over_kappa")[0], fit["K_over_kappa_1"]["value"])


def test_fit_needs_three_usable_runs():
    rows = _rows([1.0, 3.0], [1.5, 1.4], 0.01, "beta") + [{"name": "failed", "m": 5.0, "beta": None}]
    fit = fits.fit_beta(rows)
    assert "at least 3" in fit["error"] and fit["excluded"] == ["failed"]


def test_a_worker_with_other_versions_fails_the_run_without_computing(tmp_path):
    from compacta.campaign import worker
    spec = parse(BASE).runs[0]
    result = worker.execute(spec.to_json(), "x", str(tmp_path), dict(identity.versions(), compacta="0.0.0"))
    assert result["status"] == "failed" and result["error"]["type"] == "RuntimeError"
    assert "planned with" in result["error"]["message"] and result["error"]["stage"] == "versions"
    assert list(tmp_path.iterdir()) == []
