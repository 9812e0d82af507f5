"""A campaign run on some of its beds: the directory's plan is still the whole table, so status and the
report show every run; a run that is not done shows how far it compacted (a worker's recording or a partial
one) and the reason it is left, recorded with `compacta campaign note`."""
import json
import os
import shutil
import time

import pytest

import compacta
from campaign_support import tiny_table
from compacta import campaign, cli
from compacta.campaign import table
from compacta.campaign.notes import RunNotes
from compacta.campaign.store import CampaignDirectory
from compacta.campaign.summary import markdown_table, summarize

REASON = "left for the next session: about 3 h of CPU"


def _two_bed_table() -> str:
    text = tiny_table([1, 3])
    text = text.replace('beds = ["tiny"]', 'beds = ["tiny", "small"]')
    return text + "\n[bed.small]\nn = 150\ndie_diameter = 3.0e-3\nradius = 220e-6\n"


@pytest.fixture(scope="module")
def selected_run(tmp_path_factory):
    """One of the table's four runs computed (bed tiny, m = 1); the others never started."""
    root = tmp_path_factory.mktemp("notes")
    path = root / "two_beds.toml"
    path.write_text(_two_bed_table())
    os.environ.setdefault("COMPACTA_CACHE", str(root / "beds"))
    out = root / "campaign"
    counts = campaign.run(path, out, beds=["tiny"], m=[1], workers=1, report=False)
    return out, counts


def _rows(out):
    return {(row["bed"], row["m"]): row for row in campaign.status(out)["runs"]}


def test_the_plan_is_the_whole_table(selected_run):
    out, counts = selected_run
    assert counts == {"done": 1, "failed": 0, "computed": 1}
    rows = _rows(out)
    assert sorted(rows) == [("small", 1), ("small", 3), ("tiny", 1), ("tiny", 3)]
    assert [key for key, row in rows.items() if row["state"] == "done"] == [("tiny", 1)]
    assert rows["small", 3]["state"] == "pending" and "progress" not in rows["small", 3]


def test_a_run_not_done_shows_its_progress(selected_run, capsys):
    out, _ = selected_run
    directory = CampaignDirectory(out)
    rows = _rows(out)
    done = directory.recording(rows["tiny", 1]["name"])
    with compacta.open(done) as rec:
        records, rho = len(rec), float(rec.observable("density")[-1])
    shutil.copy(done, directory.partial(rows["tiny", 3]["name"]))
    writing = directory.runs_dir / f".tmp-{rows['small', 1]['name']}-4242.h5"
    shutil.copy(done, writing)
    try:
        rows = _rows(out)
        assert rows["tiny", 3]["progress"] == {"records": records, "rho": pytest.approx(rho, rel=1e-15),
                                               "source": "partial"}
        # a worker's recording with no client running it: what the next client resumes from
        assert rows["small", 1]["progress"]["source"] == "partial"
        assert cli.main(["campaign", "status", str(out)]) == 0
        assert f"partial, resumes: {records} records to rho {rho:.4f}" in capsys.readouterr().out
        # the same recording while the live client reports the run on a worker
        directory.set_running({rows["small", 1]["name"]}, time.time())
        try:
            rows = _rows(out)
            assert rows["small", 1]["state"] == "running"
            assert rows["small", 1]["progress"] == {"records": records, "rho": pytest.approx(rho, rel=1e-15),
                                                    "source": "running"}
            assert cli.main(["campaign", "status", str(out)]) == 0
            assert f"compacting: {records} records to rho {rho:.4f}" in capsys.readouterr().out
        finally:
            directory.clear_client()
    finally:
        directory.partial(rows["tiny", 3]["name"]).unlink()
        writing.unlink()


def test_a_note_names_why_runs_are_left(selected_run, capsys):
    out, _ = selected_run
    assert cli.main(["campaign", "note", str(out), "--beds", "small", "--reason", REASON]) == 0
    assert "noted 2 run(s)" in capsys.readouterr().out
    assert cli.main(["campaign", "note", str(out), "--m", "1", "--reason", "a run that is done"]) == 0
    rows = _rows(out)
    assert rows["small", 1]["note"] == "a run that is done"       # the later note replaces the earlier one
    assert rows["small", 3]["note"] == REASON
    assert "note" not in rows["tiny", 3]
    assert "note" not in rows["tiny", 1]                           # done: its note is not shown
    summary = summarize(CampaignDirectory(out))
    assert {row["note"] for row in summary["runs"] if "note" in row} == {REASON, "a run that is done"}
    assert f"| small | 3 | 1 | pending; note: {REASON} |" in markdown_table(summary)
    RunNotes(out).set(["a-run-of-other-settings"], "an orphan: its run left the plan")
    assert cli.main(["campaign", "note", str(out), "--beds", "small", "--clear"]) == 0
    assert set(RunNotes(out).load()) == {"a-run-of-other-settings", rows["tiny", 1]["name"]}
    assert cli.main(["campaign", "note", str(out), "--clear"]) == 0     # no selection: every note
    assert "cleared 2 note(s)" in capsys.readouterr().out
    assert RunNotes(out).load() == {}


def test_bad_selections_and_notes_files_are_named(selected_run, capsys):
    out, _ = selected_run
    assert cli.main(["campaign", "note", str(out), "--beds", "40k", "--reason", REASON]) == 2
    assert "no run of campaign 'tiny' matches beds 40k" in capsys.readouterr().err
    assert cli.main(["campaign", "note", str(out), "--beds", "tiny", "--reason", "  "]) == 2
    assert "--reason is empty" in capsys.readouterr().err
    notes = RunNotes(out).path
    try:
        # status and the report warn and go on: a notes file must not cost a long campaign its report
        notes.write_text(json.dumps({"format": "something else"}))
        assert cli.main(["campaign", "status", str(out)]) == 0
        assert "warning: notes not shown" in capsys.readouterr().out
        assert "not a version-1 campaign notes file" in markdown_table(summarize(CampaignDirectory(out)))
        notes.write_text("{")
        assert cli.main(["campaign", "status", str(out)]) == 0
        assert "notes.json: unreadable" in capsys.readouterr().out
        assert cli.main(["campaign", "note", str(out), "--reason", REASON]) == 2    # it is not overwritten
        assert "notes.json: unreadable" in capsys.readouterr().err and notes.read_text() == "{"
    finally:
        notes.unlink()


def test_restrict_by_exponent():
    c = table.parse(_two_bed_table())
    assert [(r.bed["name"], r.m) for r in table.restrict(c, m=[3]).runs] == [("tiny", 3), ("small", 3)]
    assert [(r.bed["name"], r.m) for r in table.restrict(c, ["small"], [1.0]).runs] == [("small", 1)]
    with pytest.raises(table.CampaignError, match="m = 2 has no runs in campaign 'tiny' on these beds"):
        table.restrict(c, ["small"], [2])


def test_a_new_client_removes_the_writer_locks_of_killed_workers(tmp_path):
    from compacta import writelock
    directory = CampaignDirectory(tmp_path)
    directory.runs_dir.mkdir(parents=True)
    stale = directory.runs_dir / "..tmp-6k-m1-seed1-abc-999999.h5.lock"
    stale.write_text("999999\n")                  # left by a worker that was killed
    live_recording = directory.runs_dir / ".tmp-6k-m3-seed1-def-4242.h5"
    lock = writelock.acquire(live_recording)        # a writer that still runs
    try:
        directory.remove_stale_temporaries()
        assert not stale.exists()
        assert os.path.exists(writelock.lock_path(live_recording))
    finally:
        lock.release()
