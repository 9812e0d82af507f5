"""`compacta campaign run --reanalyse`: the selected done runs are analysed again from their recordings (a
statistic added within the same analysis schema leaves a run done, so nothing else redoes it); the
recordings are not rewritten and runs outside the selection are not touched."""
import json
import os

import pytest

from campaign_support import tiny_table
from compacta import campaign, cli
from compacta.campaign.store import CampaignDirectory
from compacta.campaign.summary import markdown_table, summarize
from compacta.campaign.table import RunSpec


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A tiny table of two runs (m = 1, 3), both done."""
    root = tmp_path_factory.mktemp("reanalyse")
    path = root / "tiny.toml"
    path.write_text(tiny_table([1, 3], name="reanalyse"))
    os.environ.setdefault("COMPACTA_CACHE", str(root / "beds"))
    out = root / "campaign"
    counts = campaign.run(path, out, workers=1, report=False)
    assert counts == {"done": 2, "failed": 0, "computed": 2}
    return path, out


def _files(out):
    """{run name: (analysis mtime, recording (inode, mtime))}."""
    directory = CampaignDirectory(out)
    return {run["name"]: (directory.analysis(run["name"]).stat().st_mtime_ns,
                          (directory.recording(run["name"]).stat().st_ino,
                           directory.recording(run["name"]).stat().st_mtime_ns))
            for run in directory.plan()["runs"]}


def _name_at(out, m):
    return next(run["name"] for run in CampaignDirectory(out).plan()["runs"] if RunSpec.from_json(run["spec"]).m == m)


def test_without_the_flag_done_runs_are_skipped(finished):
    path, out = finished
    before = _files(out)
    assert campaign.run(path, out, workers=1, report=False)["computed"] == 0
    assert _files(out) == before


def test_reanalyse_redoes_only_the_selected_analyses_and_keeps_the_recordings(finished, capfd):
    path, out = finished
    before = _files(out)
    events_before = len(CampaignDirectory(out).events())
    assert cli.main(["campaign", "run", str(path), "--out", str(out), "--m", "3", "--reanalyse", "--dry-run"]) == 0
    assert "1 to run (1 of them only analysed: their recordings exist)" in capfd.readouterr().out
    assert _files(out) == before                                   # a dry run writes nothing

    assert cli.main(["campaign", "run", str(path), "--out", str(out), "--m", "3", "--reanalyse", "--workers", "1",
                     "--no-report"]) == 0
    after = _files(out)
    again, untouched = _name_at(out, 3), _name_at(out, 1)
    assert after[untouched] == before[untouched]
    assert after[again][0] != before[again][0]                     # its analysis was written again
    assert after[again][1] == before[again][1]                     # from the same recording, not a new one
    events = CampaignDirectory(out).events()[events_before:]
    assert [(e["event"], e["run"], e.get("analysis_only")) for e in events] == [
        ("submitted", again, True), ("done", again, True)]
    analysis = json.loads(CampaignDirectory(out).analysis(again).read_text())
    assert analysis["campaign"]["analysis_only"] and analysis["campaign"]["compaction"]["steps"] > 0
    status = {run["name"]: run for run in campaign.status(out)["runs"]}
    assert {run["state"] for run in status.values()} == {"done"}
    # status gives the run's seconds, the compaction's included, not those of its last analysis alone
    assert status[again]["seconds"] == pytest.approx(analysis["campaign"]["seconds"]
                                                      + analysis["campaign"]["compaction"]["seconds"])
    row = next(r for r in summarize(CampaignDirectory(out))["runs"] if r["name"] == again)
    assert row["timing"]["seconds"] == status[again]["seconds"]      # the summary gives the same figure


def test_the_summary_carries_the_force_network_at_the_onset(finished):
    _, out = finished
    directory = CampaignDirectory(out)
    summary = summarize(directory)
    table = markdown_table(summary)
    for row in summary["runs"]:
        network = json.loads(directory.analysis(row["name"]).read_text())["jamming"]["network_at_onset"]
        assert row["network_at_onset"] == network and network["Z"] > 0
        assert f"{network['Z']:.3f}, {network['isostatic_ratio']:.3f}" in table
