"""`compacta resume` continues a recorded compaction from its last complete record on the path the uninterrupted
run takes: after a SIGKILL at a random time, and from cuts inside the jamming schedule's fine steps and its
ramp, every record of the resumed recording equals the uninterrupted run's bit for bit (positions, contact
forces, every observable but the timings and the collider's rebuilds). Recordings that cannot be resumed are
refused by name."""
import subprocess

import h5py
import numpy as np
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("needs the compiled module _compacta", allow_module_level=True)

from compacta import cli  # noqa: E402
from compacta.resume import copy_complete_records  # noqa: E402
from run_support import comparable_records as records  # noqa: E402

# 300 spheres through jamming on a coarse schedule (1e-2 per step, 2e-3 through the onset): a few seconds.
BED = ["--n", "300", "--diameter", "3.5e-3", "--radius", "220e-6"]
SCHEDULE = ["--strain-increment", "1e-2", "--jamming-increment", "2e-3", "--jamming-span", "0.01"]
RHO = "0.72"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("resume")
    path = folder / "reference.h5"
    assert cli.main(["compact", *BED, *SCHEDULE, "--rho-max", RHO, "--out", str(path), "--quiet"]) == 0
    return path, records(path)


def jammed_and_density(path):
    with compacta.open(path) as rec:
        return rec.observable("jammed"), rec.observable("density")


def test_the_reference_crosses_the_schedule(reference):
    """The cuts below land in each part of the schedule: unjammed fine steps, the jammed span, the ramp."""
    path, full = reference
    jammed, density = jammed_and_density(path)
    assert len(full) > 30 and jammed[0] == 0 and jammed[-1] == 1
    steps = np.diff(np.log(density))
    assert steps.max() > 3 * steps[: np.argmax(jammed)].min(), "the ramp back to the nominal increment"


@pytest.mark.parametrize("where", ["unjammed", "jammed_span", "ramp"])
def test_resume_from_a_cut_is_the_uninterrupted_path(reference, tmp_path, where):
    path, full = reference
    jammed, density = jammed_and_density(path)
    onset = int(np.argmax(jammed))
    log_steps = np.diff(np.log(density))
    ramp = int(np.argmax(log_steps > 1.5 * log_steps[onset])) + 1
    cut = {"unjammed": onset // 2, "jammed_span": onset + 2, "ramp": ramp + 1}[where]
    assert 0 < cut < len(full) - 1
    cut_file = tmp_path / "cut.h5"
    copy_complete_records(str(path), str(cut_file), cut, {})
    assert records(cut_file) == full[:cut]
    assert cli.main(["resume", str(cut_file), "--quiet"]) == 0
    assert records(cut_file) == full
    with compacta.open(cut_file) as rec:
        assert rec.parameters["resumed_at_step"] == [cut]


def test_resume_after_sigkill_is_the_uninterrupted_path(reference, tmp_path, launcher):
    path, full = reference
    out = tmp_path / "killed.h5"
    proc = subprocess.Popen([launcher, "compact", *BED, *SCHEDULE, "--rho-max", RHO, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in proc.stdout:  # kill it mid-run, once a third of the records are on disk
        if line[:5].strip().isdigit() and int(line[:5]) >= len(full) // 3:
            break
    proc.kill()
    proc.wait()
    with compacta.open(out) as rec:
        kept = len(rec)
    assert 0 < kept < len(full)
    with pytest.raises(OSError):  # the killed writer left HDF5's "open for writing" mark
        h5py.File(out, "r+").close()
    resumed = tmp_path / "resumed.h5"
    assert cli.main(["resume", str(out), "--out", str(resumed), "--quiet"]) == 0
    assert records(resumed) == full
    assert records(out)[:kept] == full[:kept], "the input is left as it was"


def test_a_finished_run_compacts_further_with_a_new_target(reference, tmp_path):
    path, full = reference
    further = tmp_path / "further.h5"
    assert cli.main(["resume", str(path), "--out", str(further), "--quiet"]) == 2  # already at rho_max
    assert not further.exists()
    assert cli.main(["resume", str(path), "--out", str(further), "--rho-max", "0.75", "--quiet"]) == 0
    with compacta.open(further) as rec:
        assert rec.observable("density")[-1] == pytest.approx(0.75, rel=1e-9)
        assert np.array_equal(rec.steps, np.arange(len(rec))) and len(rec) > len(full)
        assert rec.parameters["rho_max"] == 0.75
    assert records(further)[: len(full)] == full


def test_replay_restores_the_retry_refinement():
    """Two retries in the last recorded step leave a quarter of the increment, which the next step doubles."""
    punch = compacta.PunchController(strain_increment=1e-2, jamming_increment=0, until=compacta.density(0.9))
    punch.replay(0.55, [0.56, 0.57], [0, 0], [0, 2])
    assert punch.refinement == 0.5
    with pytest.raises(ValueError, match="already run"):
        punch.replay(0.55, [0.56], [0], [0])


def test_replay_of_two_retries_in_a_fine_step_ends_the_schedule():
    """The schedule's second failure in one step takes the nominal increment: a replay ends the schedule there."""
    punch = compacta.PunchController(strain_increment=1.6e-2, jamming_increment=1e-3, until=compacta.density(0.9))
    punch.replay(0.55, [0.5505, 0.56], [0, 1], [0, 2])
    assert not punch.in_jamming_schedule and punch.schedule_cut_at == 0.5505 and punch.refinement == 1.0


def test_a_recording_made_before_the_ramp_and_the_unjammed_test_resumes_on_its_own_schedule(reference, tmp_path):
    """A recording without /parameters@jamming_ramp, jamming_restart and unjammed_fraction was made when the
    increment doubled after the span whatever came next and any overlap above 1e-9 loaded the bed: resume
    replays and continues it so. A recording with them takes them back as recorded."""
    from compacta.recording import Recording
    from compacta.resume import settings_of
    path, _ = reference
    with Recording(str(path)) as rec:
        now = settings_of(rec)
    assert (now.jamming_ramp, now.jamming_restart, now.unjammed_fraction) == (10 ** 0.1, True, 0.05)
    old = tmp_path / "old.h5"
    copy_complete_records(str(path), str(old), 5, {})
    with h5py.File(old, "r+") as f:
        for key in ("jamming_ramp", "jamming_restart", "unjammed_fraction"):
            del f["parameters"].attrs[key]
    with Recording(str(old)) as rec:
        before = settings_of(rec)
    assert (before.jamming_ramp, before.jamming_restart, before.unjammed_fraction) == (2.0, False, 0.0)


def test_recordings_that_cannot_be_resumed_are_refused(reference, tmp_path):
    path, _ = reference
    no_solver = tmp_path / "no_solver.h5"
    copy_complete_records(str(path), str(no_solver), 5, {"fields": ["positions", "punch"]})
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = 1
    script = tmp_path / "script.h5"
    copy_complete_records(str(path), str(script), 5, {})
    with h5py.File(script, "r+") as f:
        del f["parameters"].attrs["strain_increment"]
    for bad, says in [(no_solver, "solver"), (foreign, "not a compacta recording"), (script, "compacta compact"),
                      (tmp_path / "missing.h5", "no such file")]:
        with pytest.raises(ValueError, match=says):
            cli_resume(bad)


def cli_resume(path):
    """`compacta resume` in this process, raising what the command would report in one line."""
    from compacta.cli.resume import _resume
    import argparse
    _resume(argparse.Namespace(recording=str(path), out=None, rho_max=None, max_iterations=None, quiet=True))



def test_appending_to_a_recording_whose_rows_do_not_line_up_is_refused(reference, tmp_path):
    """A recorder told to append checks that every per-record dataset ends at /compacta@records."""
    path, _ = reference
    target = tmp_path / "ragged.h5"
    copy_complete_records(str(path), str(target), 4, {})
    with h5py.File(target, "r+") as f:
        f["observables/density/value"].resize(5, axis=0)
    from compacta.resume import resume_scene
    with compacta.open(target) as rec:
        assert len(rec) == 4
    scene = resume_scene(path, out=tmp_path / "fine.h5", rho_max=0.74)  # a scene to hang the recorder on
    scene.engines[-1] = compacta.Hdf5Recorder(target, append=True, label="recorder")
    with pytest.raises(ValueError, match="has 5 rows in /observables/density/value but 4 complete records"):
        scene.advance()
