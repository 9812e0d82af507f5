"""One step count everywhere: a run's printed curve, its recording, rec[k], rec.at(step=), render --step,
the viewer's API and a failure's message number the steps alike, from 0."""
import contextlib
import io
import json
import re
import urllib.request

import numpy as np
import pytest

import compacta
from compacta import cli

BED = ["--n", "300", "--diameter", "3.5e-3", "--radius", "220e-6"]
CURVE_LINE = re.compile(r"^\s*(\d+)\s+(\d\.\d{4})\s")


@pytest.fixture(scope="module")
def compacted(tmp_path_factory):
    """One small compaction, made once whichever test asks first: its recording and the lines it printed."""
    if compacta._compacta is None:
        pytest.skip("needs the compiled module _compacta")
    out = tmp_path_factory.mktemp("steps") / "run.h5"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        assert cli.main(["compact", *BED, "--rho-max", "0.5", "--out", str(out)]) == 0
    return out, stdout.getvalue().splitlines()


@pytest.fixture(scope="module")
def run(compacted):
    return compacted[0]


def test_one_run_numbered_alike_everywhere(run, compacted, capsys, tmp_path):
    printed = compacted[1]
    curve = [(int(m.group(1)), float(m.group(2))) for m in map(CURVE_LINE.match, printed) if m]
    steps = [s for s, _ in curve]
    assert steps[0] == 0 and steps == list(range(len(steps)))
    done = [line for line in printed if line.startswith("done:")][0]
    assert f"{len(steps)} steps (steps 0..{steps[-1]})" in done

    with compacta.open(run) as rec:
        assert list(rec.steps) == steps                              # the recording numbers them alike
        np.testing.assert_allclose(rec.observables["density"], [rho for _, rho in curve], atol=5e-5)
        for k in (0, len(rec) // 2, len(rec) - 1):
            assert rec[k].step == steps[k] and rec.at(step=steps[k]).record == k
            assert f"(step {steps[k]})" in rec[k].label
        assert f"steps 0..{steps[-1]}" in repr(rec)

    last = steps[-1]
    assert cli.main(["render", str(run), "--step", str(last), "--out", str(tmp_path / "a.png"), "--width", "200"]) == 0
    assert f"record {len(steps) - 1} (step {last}," in capsys.readouterr().out
    assert cli.main(["render", str(run), "--step", str(last + 1), "--out", str(tmp_path / "b.png")]) == 2
    assert f"step {last + 1} was not recorded (recorded steps 0..{last})" in capsys.readouterr().err

    from compacta.viewer import ViewerServer
    server = ViewerServer(str(run), port=0).start()
    try:
        with urllib.request.urlopen(server.url + "api/summary", timeout=30) as response:
            summary = json.loads(response.read())
    finally:
        server.stop()
    assert summary["steps"] == steps


def test_a_failure_at_the_first_step_is_step_0(run, capsys):
    # One L-BFGS iteration cannot relax a 30 % strain: the first step fails after its retries.
    out = run.parent / "fails.h5"
    code = cli.main(["compact", *BED, "--rho-max", "0.62", "--jamming-increment", "0", "--strain-increment", "0.3",
                     "--max-iterations", "1", "--out", str(out)])
    assert code == 1
    captured = capsys.readouterr()
    assert "compacta compact: error: step 0: relaxation did not converge" in captured.err
    assert not [line for line in captured.out.splitlines() if CURVE_LINE.match(line)]   # no step completed
    with compacta.open(out) as rec:
        assert len(rec) == 0


def test_a_live_scene_numbers_its_state_as_the_recording_would(run):
    from compacta.compaction import CompactionSettings, build_scene, last_step, law_from
    bed = compacta.random_loose_bed(40, 3e-3, 2.2e-4, seed=1, density=0.2)
    scene = build_scene(bed, law_from("storakers", m=5, kappa=245e9), CompactionSettings(rho_max=0.3),
                        out=str(run.parent / "live.h5"))
    assert scene.state().label == "scene before its first step" and last_step(scene) == -1
    scene.advance()
    scene.advance()
    assert scene.step == 2 and last_step(scene) == 1 and scene.state().step == 1
    assert str(scene).startswith("Scene after step 1:")
    scene["recorder"].close()
    with compacta.open(run.parent / "live.h5") as rec:
        assert list(rec.steps) == [0, 1] and rec[-1].step == scene.state().step


def test_rho_outside_the_recorded_range_is_an_error(run):
    with compacta.open(run) as rec:
        high = float(rec.observables["density"].max())
        assert rec.at(rho=high).record == len(rec) - 1
        with pytest.raises(ValueError, match=r"rho = 0.99 is outside the recorded densities 0\.45\d\d\.\.0\.5000"):
            rec.at(rho=0.99)
        with pytest.raises(ValueError, match="outside the recorded densities"):
            rec.at(rho=0.1)


def test_thermo_lines_of_a_scene_script_number_steps_as_the_recording(run):
    import io
    from compacta.compaction import CompactionSettings, build_scene, law_from
    bed = compacta.random_loose_bed(40, 3e-3, 2.2e-4, seed=1, density=0.2)
    out = run.parent / "thermo.h5"
    scene = build_scene(bed, law_from("storakers", m=5, kappa=245e9), CompactionSettings(rho_max=0.3,
                                                                                         jamming_increment=0.0),
                        out=str(out))
    text = io.StringIO()
    steps = scene.run_until(lambda s: s["punch"].done, thermo=4, stream=text)
    scene["recorder"].close()
    lines = text.getvalue().splitlines()
    assert lines[0].split()[:3] == ["step", "rho", "sigma_up[Pa]"]
    printed = [int(line.split()[0]) for line in lines[1:]]
    expected = list(range(3, steps, 4)) + ([steps - 1] if steps % 4 else [])
    assert printed == expected and steps > 4
    with compacta.open(out) as rec:
        assert int(rec.steps[-1]) == printed[-1]
        assert float(lines[-1].split()[1]) == pytest.approx(rec.observables["density"][-1], abs=5e-5)
    with pytest.raises(ValueError, match="thermo must be a positive"):
        scene.run_until(lambda s: True, thermo=-1)
