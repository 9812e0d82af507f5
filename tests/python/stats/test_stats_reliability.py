"""Statistics that know their limits (compacta.stats.reliability, doc/statistics.md): on a real 300-sphere
recording every interval that crosses a physical bound carries a warning next to it and the JSON marks every
statistic; too few bulk particles, a bound crossed, a parameter not identifiable and a run that unloads are
each said."""
import json
import re

import numpy as np
import pytest

import synthetic_recording as sr

from compacta import cli
from compacta.cli.analyze import _fmt
from compacta.analysis import analyze
from compacta.stats import reliability

PRINTED = re.compile(r"(\w+) = (-?[\d.e+-]+) \[([^\]]*)\]( \((?:!|\?)\))?")


def estimates(node, path=""):
    """(path, name, entry) of every {value, ci95} entry in the JSON."""
    if isinstance(node, dict):
        for key, value in node.items():
            if isinstance(value, dict) and "value" in value and "ci95" in value:
                yield f"{path}/{key}", key, value
            else:
                yield from estimates(value, f"{path}/{key}")
    elif isinstance(node, list):
        for k, value in enumerate(node):
            yield from estimates(value, f"{path}/{k}")


@pytest.fixture(scope="module")
def real(small_compaction, tmp_path_factory):
    recording = small_compaction
    out = tmp_path_factory.mktemp("reliability") / "analysis.json"
    return recording, out


def test_300_spheres_no_bound_crossed_without_a_warning(real, capsys):
    recording, out = real
    assert cli.main(["analyze", recording, "--json", str(out), "--states=-1,-8,-16,-24"]) == 0
    printed = capsys.readouterr().out
    j = json.loads(out.read_text())
    found = list(estimates({k: j[k] for k in ("jamming", "pressure", "forces", "radii", "fabric")}))
    assert len(found) > 100
    for path, name, entry in found:
        assert entry["reliability"] in reliability.LEVELS, path
        if reliability.crosses_bound(name, entry) or entry.get("identifiable") is False:
            assert entry["reliability"] == "unreliable" and entry["warnings"], path
    # every printed interval that crosses its physical bound has the (!) mark next to it
    shown = PRINTED.findall(printed)
    assert len(shown) >= 6
    for name, value, interval, mark in shown:
        ends = [None if e.strip().startswith("?") else float(e.split()[0]) for e in interval.split(",")]
        if reliability.crosses_bound(name, {"value": float(value), "ci95": ends}):
            assert mark == " (!)", (name, value, interval)
    # 300 spheres hold about 30 bulk particles: the jamming fit says it cannot be used, in plain words
    median_bulk = np.median(np.array(j["steps"]["n_bulk"])[np.array(j["steps"]["loaded"])])
    assert median_bulk < reliability.MIN_BULK
    assert j["jamming"]["reliability"] == "unreliable" and "too few bulk particles" in j["jamming"]["warnings"][0]
    assert not any(j["steps"]["Z_reliable"])
    assert "(!) too few bulk particles" in printed
    assert "jamming fit (rho_c, Z_c, Z_0, theta): do not use" in printed
    assert "what this run supports" in printed


def test_an_interval_across_a_bound_is_flagged_and_printed_so():
    entry = {"value": 0.43, "ci95": [-16.0, 1.4]}        # the Z_c of the 300-sphere bed
    assert reliability.assess_parameter("Z_c", entry) == "unreliable"
    assert "crosses the physical bound Z_c >= 0" in entry["warnings"][0]
    assert _fmt(entry) == "0.43 [-16, 1.4] (!)"
    radius_peak = {"value": -11500.0, "ci95": [-30000.0, -2000.0]}
    assert reliability.assess_parameter("a_0", radius_peak) == "unreliable"
    inside = {"value": 5.2, "ci95": [3.3, 6.0]}
    assert reliability.assess_parameter("Z_c", inside) == "ok" and _fmt(inside) == "5.2 [3.3, 6] "[:-1]
    at_bound = {"value": 0.02, "ci95": [0.02, 0.3], "ci95_at_bound": [True, False]}
    assert reliability.assess_parameter("theta", at_bound) == "doubtful" and _fmt(at_bound).endswith("(?)")
    lost = {"value": 3.0, "ci95": [None, None], "identifiable": False, "not_identifiable": "flat likelihood"}
    assert reliability.assess_parameter("alpha", lost) == "unreliable" and "not identifiable" in lost["warnings"][0]
    a20 = {"value": 4.0, "ci95": [3.0, 5.5]}                 # a_20 <= 5 for any non-negative density of |cos|
    assert reliability.assess_parameter("a20", a20) == "unreliable"


def test_a_run_that_unloads_is_fitted_on_its_loading_branch(tmp_path):
    plain = analyze(sr.make_compaction(tmp_path / "plain.h5", height_radii=12.0), states=[-1]).json
    unloads = analyze(sr.make_compaction(tmp_path / "unloads.h5", height_radii=12.0, unloading_records=4),
                      states=[-1]).json
    assert unloads["branch"] == {"peak_record": 13, "unloading_records": 4}
    for fit, names in (("jamming", ("rho_c", "Z_c", "Z_0", "theta")), ("pressure", ("K", "beta"))):
        for name in names:       # the same fit as the run without the unloading records
            assert unloads[fit][name]["value"] == plain[fit][name]["value"]
        assert any("loading branch only (records 0..13)" in w for w in unloads[fit]["warnings"])
        assert not any("loading branch" in w for w in plain[fit]["warnings"])


def test_a_bed_with_enough_bulk_particles_passes(tmp_path):
    j = analyze(sr.make_compaction(tmp_path / "big.h5"), states=[-1]).json
    loaded = np.array(j["steps"]["loaded"])
    assert np.median(np.array(j["steps"]["n_bulk"])[loaded]) >= reliability.MIN_BULK
    assert j["jamming"]["reliability"] == "ok" and j["pressure"]["reliability"] == "ok"
    assert all(np.array(j["steps"]["Z_reliable"])[loaded])


def test_radius_limit_recovers_a_gamma_in_u():
    from compacta.stats.radius_limit import fit_radius_limit
    rng = np.random.default_rng(5)
    shape, rate = 2.5, 1.5
    x = rng.gamma(shape, 1 / rate, 3000) ** (1 / 3)                 # u = x^3 ~ u^(shape-1) exp(-rate u)
    fit = fit_radius_limit(x, normalise=False)
    low, high = fit["gamma"]["ci95"]
    assert low < shape + 2 / 3 < high                                 # gamma = e + 2 - 1/q, e = shape - 1
    assert fit["k"]["ci95"][0] < rate < fit["k"]["ci95"][1]
    assert high - low < 0.4 and fit["goodness_of_fit"]["describes_data"]
    # a sample the limit does not describe (two populations) is flagged by its KS test
    two = np.concatenate([rng.gamma(30, 1 / 30, 1500), rng.gamma(30, 1 / 10, 1500)]) ** (1 / 3)
    assert not fit_radius_limit(two, normalise=False)["goodness_of_fit"]["describes_data"]


def test_radius_fits_that_are_not_identifiable_carry_their_limit(real):
    recording, out = real
    if not out.exists():                      # written by the 300-sphere test above, unless run alone
        assert cli.main(["analyze", recording, "--json", str(out), "--states=-1,-8,-16,-24", "--quiet"]) == 0
    j = json.loads(out.read_text())
    lost = [(s["record"], kind, s[kind]) for s in j["radii"]["states"] for kind in ("pp", "pp_near_wall", "pw")
            if s[kind].get("identifiable") is False]
    assert lost
    for record, kind, fit in lost:
        if fit["n"] >= 50:
            assert fit["limit"]["reliability"] in reliability.LEVELS, (record, kind)
            assert fit["limit"]["k"]["value"] > 0
