"""Whole scenes through the Python package: a small die compaction (Storakers m = 5) that converges at
every step and records every step, a killed run that keeps its records, scenes without walls or without a
recorder, clear errors for bad input, label lookup and Python engines."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)
import h5py  # noqa: E402

from compacta import packing  # noqa: E402
from equilibrium import net_force_residual  # noqa: E402

R = 220e-6
D = 12 * R
TOL = 1e-9


class Probe(compacta.Engine):
    """Records what every step ended with (runs after the relaxation and the recorder)."""

    def __init__(self, label="probe"):
        super().__init__(label)
        self.steps, self.relaxation, self.measures, self.resolution = [], [], [], []

    def run(self, scene):
        self.steps.append(scene.step)
        self.relaxation.append(scene.relaxation)
        self.measures.append(scene.measure())
        self.resolution.append(scene.contact_resolution)


def die_scene(bed, m=5.0, strain=1e-2, rho=0.72, max_iterations=200, recorder=None, probe=True, fire_after=20):
    scene = compacta.Scene.die(bed, law=compacta.StorakersPlastic(kappa=245e9, m=m))
    # Uniform steps of `strain` (no jamming schedule): the path these tests describe.
    engines = [compacta.PunchController(strain_increment=strain, jamming_increment=0, until=compacta.density(rho),
                                        label="punch"),
               compacta.NeighbourCollider(label="collider"),
               compacta.NewtonRelaxation(tol=TOL, max_iterations=max_iterations, fire_after=fire_after,
                                              label="relax")]
    if recorder is not None:
        engines.append(recorder)
    if probe:
        engines.append(Probe())
    scene.engines = engines
    return scene


@pytest.fixture(scope="module")
def compaction(tmp_path_factory):
    """A 150-sphere ballistic bed (D/R = 12) compacted by 1 % strain steps to rho = 0.72, every step recorded.

    The iteration budget is raised from the default 200: around jamming onset a solve of this bed takes up
    to ~400 Newton iterations (the tolerance stays 1e-9)."""
    path = tmp_path_factory.mktemp("compaction") / "m5.h5"
    bed = packing.deposit(150, D, R, seed=3)
    scene = die_scene(bed, max_iterations=1000,
                      recorder=compacta.Hdf5Recorder(path, label="recorder", parameters={"seed": 3}))
    steps = scene.run_until(lambda s: s["punch"].done, max_steps=500)
    return scene, steps, path


def test_compaction_converges_at_every_step(compaction):
    scene, steps, _ = compaction
    probe = scene["probe"]
    assert scene["punch"].done
    assert probe.steps == list(range(steps))
    for step, r, resolution in zip(probe.steps, probe.relaxation, probe.resolution):
        assert r["converged"], f"step {step}"
        # Unjammed: no overlap gamma/(2R) above the step's contact resolution, 5 % of its strain (PunchController).
        assert 0 < resolution <= 0.05 * -np.log1p(-1e-2) * (1 + 1e-12)  # the last step is clipped to rho_max
        assert r["residual"] <= TOL if r["jammed"] else r["residual"] <= resolution, f"step {step}: {r}"
        assert np.isfinite(r["mean_force"])
    # The last increment is clipped: the target density is hit exactly.
    assert probe.measures[-1]["density"] == pytest.approx(0.72, rel=1e-12)


def test_pressure_rises_after_jamming(compaction):
    scene, _, _ = compaction
    probe = scene["probe"]
    jammed = np.array([r["jammed"] for r in probe.relaxation])
    assert not jammed[0], "a ballistic bed (rho ~ 0.42) is not jammed"
    assert jammed[-1]
    first = int(np.argmax(jammed))
    assert jammed[first:].all(), "the bed unjammed again under monotonic compaction"
    sigma = np.array([m["sigma_upper"] for m in probe.measures])
    lower = np.array([m["sigma_lower"] for m in probe.measures])
    density = np.array([m["density"] for m in probe.measures])
    assert 0.5 < density[first] < 0.6, f"jamming at rho = {density[first]}"
    # Rearrangements may drop the pressure for a step; over any five steps it rises.
    assert np.all(sigma[first + 5:] > sigma[first:-5]), sigma[first:]
    assert sigma[-1] > 50 * sigma[first]
    # Frictionless die: in a jammed equilibrium both punches carry the same axial force.
    np.testing.assert_allclose(sigma[first:], lower[first:], rtol=1e-6)


def test_open_reads_every_record(compaction):
    scene, steps, path = compaction
    probe = scene["probe"]
    with compacta.open(path) as rec:
        assert len(rec) == steps
        np.testing.assert_array_equal(rec.steps, np.arange(steps))
        assert rec.n_particles == scene.n_particles
        assert rec.parameters["law"] == "storakers"
        assert rec.parameters["m"] == 5.0
        assert rec.parameters["seed"] == 3
        assert rec.wall_names == ["lower_punch", "upper_punch", "die"]
        for name in ("density", "sigma_upper", "residual", "converged"):
            assert rec.observable(name).shape == (steps,)
        np.testing.assert_allclose(rec.observable("density"), [m["density"] for m in probe.measures], rtol=1e-14)
        np.testing.assert_allclose(rec.observable("sigma_upper"), [m["sigma_upper"] for m in probe.measures],
                                   rtol=1e-12)
        assert np.all(rec.observable("converged") == 1.0)
        for k in range(len(rec)):
            x = rec.positions(k)
            assert x.shape == (scene.n_particles, 3) and np.all(np.isfinite(x))
            pairs, walls = rec.pair_contacts(k), rec.wall_contacts(k)
            assert np.all(pairs["i"] < pairs["j"])
            assert np.all(pairs["overlap"] > 0) and np.all(walls["delta"] > 0)
            np.testing.assert_array_equal(walls["overlap"], 2 * walls["delta"])
        # The last record is the scene's final state.
        np.testing.assert_array_equal(rec.positions(-1), scene.positions)
        final = scene.pair_contacts()
        np.testing.assert_array_equal(rec.pair_contacts(-1)["force"], final["force"])
        with pytest.raises(IndexError):
            rec.positions(steps)


KILLED_RUN = textwrap.dedent("""
    import sys
    import compacta
    from compacta import packing

    class Announce(compacta.Engine):
        def run(self, scene):
            print(scene["recorder"].records, flush=True)

    R = 220e-6
    bed = packing.deposit(150, 12 * R, R, seed=3)
    scene = compacta.Scene.die(bed, law=compacta.StorakersPlastic(kappa=245e9, m=5))
    scene.engines = [compacta.PunchController(strain_increment=2e-3, jamming_increment=0, until=compacta.density(0.72),
                                              label="punch"),
                     compacta.NeighbourCollider(),
                     compacta.NewtonRelaxation(tol=1e-9, max_iterations=1000),
                     compacta.Hdf5Recorder(sys.argv[1], label="recorder"),
                     Announce()]
    scene.run_until(lambda s: s["punch"].done, max_steps=10000)
    print("finished", flush=True)
""")


@pytest.mark.parametrize("delay", [0.0, 0.004, 0.015])
def test_killed_run_keeps_its_records(tmp_path, delay):
    """SIGKILL after the 6th record, at once or a few ms later (maybe in the middle of writing the next)."""
    script = tmp_path / "run.py"
    script.write_text(KILLED_RUN)
    path = tmp_path / "killed.h5"
    child = subprocess.Popen([sys.executable, str(script), str(path)], stdout=subprocess.PIPE, text=True,
                             env=dict(os.environ))
    seen = 0
    try:
        for line in child.stdout:
            assert line.strip() != "finished", "the run finished before it could be killed"
            seen = int(line)
            if seen >= 6:
                time.sleep(delay)
                child.send_signal(signal.SIGKILL)
                break
    finally:
        child.kill()
        child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL
    assert seen >= 6
    with h5py.File(path, "r", locking=False, swmr=True) as f:  # a killed SWMR writer's file (file-format.md)
        records = int(f["compacta"].attrs["records"])
    assert records >= seen
    with compacta.open(path) as rec:
        assert len(rec) == records
        np.testing.assert_array_equal(rec.steps, np.arange(records))
        assert np.all(rec.observable("converged") == 1.0)
        for k in range(len(rec)):
            assert np.all(np.isfinite(rec.positions(k)))
            rec.pair_contacts(k)
            rec.wall_contacts(k)


LONG_STEP = textwrap.dedent("""
    import signal
    import compacta
    from compacta import packing

    # Python keeps SIGINT ignored when its parent ignored it (a test run started in the background):
    # give this script the interactive interpreter's Ctrl-C.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    R = 220e-6
    bed = packing.deposit(1000, 20 * R, R, seed=3)
    scene = compacta.Scene.die(bed, law=compacta.StorakersPlastic(kappa=245e9, m=1))
    # One increment of 30 % relaxed by gradient flow: ~2e5 iterations, many seconds on any machine.
    scene.engines = [compacta.PunchController(strain_increment=0.3, jamming_increment=0, until=compacta.density(0.9)),
                     compacta.NeighbourCollider(),
                     compacta.GradientFlowRelaxation(tol=1e-9, max_iterations=10**9)]
    print("start", flush=True)
    try:
        scene.run(1)
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("interrupted", scene.interrupted, scene.step, flush=True)
        try:
            scene.run(1)
        except compacta.InputError as err:
            print("refused", err, flush=True)
""")


def test_ctrl_c_stops_a_long_step(tmp_path):
    """SIGINT reaches the solver inside one long step; the half-done scene then refuses to run on."""
    script = tmp_path / "long_step.py"
    script.write_text(LONG_STEP)
    child = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        assert child.stdout.readline().strip() == "start"
        time.sleep(1.0)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=120)
        waited = time.monotonic() - sent
    finally:
        child.kill()
        child.wait(timeout=30)
    lines = out.splitlines()
    assert lines[0] == "interrupted True 0", out
    assert lines[1].startswith("refused Scene: an interrupt stopped step 0 before it finished"), out
    assert waited < 10.0, f"the interrupt took {waited:.1f} s to stop the step"


def test_scene_without_walls_computes_no_wall_contacts():
    scene = compacta.Scene()
    scene.set_law(compacta.StorakersPlastic(kappa=245e9, m=5))
    centres = np.array([[1.9 * R * k, 0.02 * R * k, 0.0] for k in range(6)])
    scene.add_spheres(centres, np.array([R]))
    scene.engines = [compacta.NeighbourCollider(label="collider"), compacta.NewtonRelaxation()]
    assert len(scene.pair_contacts()["force"]) == 0  # no candidates yet: nothing evaluated
    scene.run(1)
    assert scene.relaxation["converged"]
    assert not scene.relaxation["jammed"]  # nothing holds the overlapping spheres together
    assert scene.n_wall_candidates == 0
    assert scene.walls == []
    walls = scene.wall_contacts()
    assert all(len(v) == 0 for v in walls.values())
    assert scene["collider"].stats["builds"] >= 1


def test_scene_without_recorder_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bed = compacta.random_loose_bed(60, D, R, seed=2, density=0.15)
    scene = die_scene(bed, strain=2e-2, probe=False)
    scene.run(5)
    assert scene.step == 5
    assert os.listdir(tmp_path) == []


def test_removing_an_engine_removes_its_work(tmp_path):
    path = tmp_path / "short.h5"
    bed = compacta.random_loose_bed(60, D, R, seed=4, density=0.15)
    recorder = compacta.Hdf5Recorder(path, ["punch"], label="recorder")
    scene = die_scene(bed, strain=2e-2, recorder=recorder, probe=False)
    scene.run(3)
    assert recorder.records == 3
    size = path.stat().st_size
    scene.engines = [e for e in scene.engines if e.label != "recorder"]
    scene.run(3)
    assert recorder.records == 3
    with compacta.open(path) as rec:
        assert len(rec) == 3
    # Without the relaxation the punch's affine predictor alone moves the particles.
    scene.engines = [scene["punch"]]
    before = scene.positions
    gap = scene.measure()["punch_gap"]
    scene.run(1)
    ratio = scene.measure()["punch_gap"] / gap
    np.testing.assert_allclose(scene.positions[:, 2], before[:, 2] * ratio, rtol=1e-13)
    np.testing.assert_array_equal(scene.positions[:, :2], before[:, :2])
    assert path.stat().st_size == size


def test_engine_subclass_in_python_runs_and_is_found_by_label():
    class Counter(compacta.Engine):
        def __init__(self):
            super().__init__("counter")
            self.seen = []

        def run(self, scene):
            self.seen.append(scene.step)

    counter = Counter()
    sparse = Counter()
    sparse.label = "sparse"
    sparse.every = 2
    scene = compacta.Scene()
    scene.engines = [counter, sparse]
    scene.run(5)
    assert counter.seen == [0, 1, 2, 3, 4]
    assert sparse.seen == [0, 2, 4]
    assert scene["counter"] is counter  # the Python object itself, with its state
    assert scene["sparse"].every == 2
    with pytest.raises(KeyError, match="nope"):
        scene["nope"]

    class Failing(compacta.Engine):
        def run(self, scene):
            raise RuntimeError("engine failed on purpose")

    scene.engines = [Failing("failing")]
    with pytest.raises(RuntimeError, match="on purpose"):
        scene.run(1)
    assert scene.step == 5


def test_run_until_with_a_python_predicate():
    class Idle(compacta.Engine):
        def run(self, scene):
            pass

    scene = compacta.Scene()
    scene.engines = [Idle("idle")]
    assert scene.run_until(lambda s: s.step >= 7, max_steps=100) == 7
    assert scene.run_until(lambda s: False, max_steps=3) == 3
    assert scene.step == 10


def _bed():
    return compacta.random_loose_bed(10, D, R, seed=1, density=0.15)


BAD_INPUTS = [
    (lambda: compacta.PunchController(step=-1e-6), ValueError, "step"),
    (lambda: compacta.PunchController(step=1e-6, strain_increment=1e-3), ValueError, "strain_increment"),
    (lambda: compacta.PunchController(strain_increment=0.7), ValueError, "strain_increment"),
    (lambda: compacta.PunchController(step=1e-6, until=0.9), TypeError, "until"),
    (lambda: compacta.PunchController(step=1e-6, label=3), TypeError, "label"),
    (lambda: compacta.density(-0.5), ValueError, "density"),
    (lambda: compacta.pressure("high"), ValueError, "pressure"),
    (lambda: compacta.NewtonRelaxation(tol=2.0), ValueError, "tol"),
    (lambda: compacta.NewtonRelaxation(linear_solver="lu"), ValueError, "linear_solver"),
    (lambda: compacta.NewtonRelaxation(max_iterations=2.5), TypeError, "max_iterations"),
    (lambda: compacta.NewtonRelaxation(max_iterations=0), ValueError, "max_iterations"),
    (lambda: compacta.NeighbourCollider(skin=-1e-6), ValueError, "skin"),
    (lambda: compacta.Hdf5Recorder("x.h5", fields=["velocity"]), ValueError, "velocity"),
    (lambda: compacta.Hdf5Recorder("/nonexistent-compacta-dir/x.h5"), ValueError, "folder"),
    (lambda: compacta.Hdf5Recorder("x.h5", every=0), ValueError, "every"),
    (lambda: compacta.StorakersPlastic(kappa=245e9, m=0.5), ValueError, "m must"),
    (lambda: compacta.StorakersPlastic(kappa=-1.0, m=5), ValueError, "kappa"),
    (lambda: compacta.HertzElastic(E=-1.0, nu=0.3), ValueError, "E "),
    (lambda: compacta.HertzElastic(E=10e9, nu=0.6), ValueError, "nu"),
    (lambda: compacta.Scene.die("a bed", law=compacta.HertzElastic(E=10e9, nu=0.3)), TypeError, "Bed"),
    (lambda: compacta.Scene.die(_bed(), law="hertz"), TypeError, "law"),
    (lambda: compacta.random_loose_bed(-1, D, R), ValueError, "n must"),
    (lambda: compacta.random_loose_bed(10, D, R, density=0.9), ValueError, "density"),
    (lambda: compacta.Bed(np.zeros((2, 3)), radius=-R, die_diameter=D), ValueError, "radius"),
]


@pytest.mark.parametrize("make, error, text", BAD_INPUTS, ids=[f"{e.__name__}-{t.strip()}" for _, e, t in BAD_INPUTS])
def test_bad_input_gives_a_clear_exception(make, error, text):
    with pytest.raises(error, match=text):
        make()


def test_compacta_errors_are_value_errors_naming_the_problem():
    assert issubclass(compacta.InputError, ValueError)
    assert issubclass(compacta.ConvergenceError, compacta.CompactaError)
    scene = compacta.Scene.die(_bed(), law=compacta.HertzElastic(E=10e9, nu=0.3))
    with pytest.raises(compacta.InputError, match="shape"):
        scene.positions = np.zeros((3, 3))
    with pytest.raises(compacta.InputError, match="steps"):
        scene.run(-1)
    with pytest.raises(TypeError, match="engines"):
        scene.engines = [object()]
    with pytest.raises(ValueError, match="label"):
        scene.engines = [compacta.NeighbourCollider(label="a"), compacta.NewtonRelaxation(label="a")]
    # A relaxation without a collider says what is missing.
    scene.engines = [compacta.NewtonRelaxation()]
    with pytest.raises(compacta.InputError, match="collider"):
        scene.run(1)
    # And without a law.
    bare = compacta.Scene()
    bare.add_spheres(np.zeros((1, 3)), np.array([R]))
    bare.engines = [compacta.NeighbourCollider(), compacta.NewtonRelaxation()]
    with pytest.raises(compacta.InputError, match="law"):
        bare.run(1)


def test_convergence_error_carries_step_and_residual():
    bed = packing.deposit(150, D, R, seed=3)
    scene = die_scene(bed, strain=5e-2, max_iterations=1, probe=False, fire_after=0)
    with pytest.raises(compacta.ConvergenceError) as info:
        scene.run_until(lambda s: s["punch"].done, max_steps=500)
    err = info.value
    assert f"step {err.step}" in str(err)
    assert np.isfinite(err.residual) and err.residual > TOL


def _run_recording_retries(scene):
    """Runs to the punch target or the first unrecoverable failure; returns (retries per step, error)."""
    retries = []
    try:
        while not scene["punch"].done:
            if not scene.advance():
                break
            retries.append(scene.step_retries)
    except compacta.ConvergenceError as err:
        return retries, err
    return retries, None


def test_a_failed_step_is_retried_with_half_the_increment():
    """A tight iteration budget and a large increment: some steps fail once and pass with a smaller punch
    increment; every step that completes is converged; the final failure says retries were tried."""
    bed = packing.deposit(150, D, R, seed=3)
    scene = die_scene(bed, strain=5e-2, max_iterations=30, fire_after=0)  # Newton alone, so it can fail
    retries, err = _run_recording_retries(scene)
    probe = scene["probe"]
    assert any(r > 0 for r in retries), "no step needed a retry: the test lost its point"
    assert all(r["converged"] and r["residual"] <= TOL for r in probe.relaxation if r["jammed"])
    assert err is not None and "retries with a refined punch increment" in str(err)


def test_without_adaptive_increments_the_first_failure_stops_the_run():
    bed = packing.deposit(150, D, R, seed=3)
    scene = compacta.Scene.die(bed, law=compacta.StorakersPlastic(kappa=245e9, m=5.0))
    scene.engines = [compacta.PunchController(strain_increment=5e-2, jamming_increment=0, until=compacta.density(0.72),
                                              adaptive=False, label="punch"),
                     compacta.NeighbourCollider(),
                     compacta.NewtonRelaxation(tol=TOL, max_iterations=30, fire_after=0)]
    retries, err = _run_recording_retries(scene)
    assert err is not None and "retries" not in str(err)
    assert all(r == 0 for r in retries)


def test_the_compact_defaults_converge_at_every_step_and_both_searches_agree():
    """The engine list `compacta compact` builds (L-BFGS, grid candidates) meets the criterion at every step,
    and the CGAL triangulation finds exactly the grid's candidate pairs on the compacted bed."""
    from compacta.compaction import CompactionSettings, build_scene
    bed = packing.deposit(150, D, R, seed=3)
    # rho 0.72: the largest overlap (0.26 R) stays under the triangulation's completeness bound (0.34 R at
    # the default skin); at 0.75 it reaches 0.35 R and the collider rightly falls back to the grid.
    settings = CompactionSettings(strain_increment=2e-2, jamming_increment=0.0, rho_max=0.72)
    assert (settings.relaxation, settings.neighbours) == ("lbfgs", "grid")
    scene = build_scene(bed, compacta.StorakersPlastic(kappa=245e9, m=5), settings)
    jammed = 0
    more = True
    while more:
        more = scene.advance()  # False after the step that reaches rho_max
        residual = net_force_residual(scene, R)
        if residual is not None:
            jammed += 1
            assert residual <= 1.01 * TOL
    assert jammed >= 5 and scene.measure()["density"] == pytest.approx(0.72)
    # Both searches on the final positions (the run's own list dates from its last rebuild, up to skin/2 ago).
    skin = scene["collider"].skin
    assert compacta.NeighbourCollider(skin=skin, search="grid").refresh(scene)
    grid = set(map(tuple, scene.candidate_pairs))
    tri = compacta.NeighbourCollider(skin=skin, search="triangulation")
    assert tri.refresh(scene)
    assert not tri.stats["last_used_grid"], tri.stats["last_fallback_reason"]
    assert set(map(tuple, scene.candidate_pairs)) == grid
    with pytest.raises(ValueError, match="search must be 'grid' or 'triangulation'"):
        build_scene(bed, compacta.StorakersPlastic(kappa=245e9, m=5), CompactionSettings(neighbours="octree"))


def test_compaction_settings_pass_the_iteration_budget_to_every_solver(capsys, tmp_path):
    """max_iterations (CLI --max-iterations) reaches the relaxation: a budget of 2 ends the first step with
    a ConvergenceError that names it, and a budget below 1 is refused when the scene is built."""
    from compacta.cli import main
    from compacta.compaction import CompactionSettings, build_scene

    bed = packing.deposit(150, D, R, seed=3)
    law = compacta.StorakersPlastic(kappa=245e9, m=5)
    for relaxation, unit in (("fire", "FIRE steps"), ("lbfgs", "L-BFGS iterations"), ("newton", "Newton iterations")):
        scene = build_scene(bed, law, CompactionSettings(max_iterations=2, relaxation=relaxation))
        scene.max_step_retries = 0
        with pytest.raises(compacta.ConvergenceError, match=f"after 2 {unit}"):
            scene.run(1)
    with pytest.raises(compacta.InputError, match="max_iterations"):
        build_scene(bed, law, CompactionSettings(max_iterations=0))
    out = tmp_path / "never.h5"
    assert main(["compact", "--n", "150", "--max-iterations", "0", "--quiet", "--out", str(out)]) != 0
    assert "--max-iterations must be >= 1" in capsys.readouterr().err
    assert not out.exists()


def test_newton_hands_a_crawling_solve_to_fire_at_the_same_criterion():
    """With fire_after = 20 the solves through jamming onset finish with FIRE; every step still meets
    |r|_inf / f_mean <= tol (checked from the contact lists, not from the solver's own report)."""
    bed = packing.deposit(150, D, R, seed=3)
    scene = die_scene(bed, strain=2e-2, rho=0.72, max_iterations=1000, fire_after=20)
    fire_steps = 0
    while not scene["punch"].done:
        if not scene.advance():
            break
        r = scene.relaxation
        fire_steps += r["fire_iterations"] > 0
        assert r["iterations"] <= 20 or r["fire_iterations"] == 0
        residual = net_force_residual(scene, R)
        if residual is not None:
            assert residual <= 1.01 * TOL
    assert fire_steps > 0, "no solve was handed to FIRE: the test lost its point"


def test_the_default_path_takes_fine_steps_through_jamming_then_ramps_to_the_nominal_increment(tmp_path):
    """CompactionSettings' jamming schedule on a real bed: 1e-3 of the gap per step while the bed is unjammed, then
    from the first jammed state 10^(1/10) more per jammed step (ten states per decade of rho - rho_c) up to 1.6e-2,
    and back to 1e-3 whenever a state is unjammed again; the recording says so."""
    from compacta.compaction import CompactionSettings, build_scene, punch_steps
    settings = CompactionSettings(rho_max=0.72)
    assert settings.jamming_increment == 1e-3 and settings.jamming_span == 0.0
    assert settings.jamming_ramp == pytest.approx(10 ** 0.1, rel=1e-15)
    bed = compacta.presets.cached_deposit(n=300, die_diameter=3.5e-3, radius=220e-6, seed=1)
    out = tmp_path / "schedule.h5"
    scene = build_scene(bed, compacta.StorakersPlastic(kappa=245e9, m=5), settings, out=str(out))
    rows = []  # (strain of the step, density after it, jammed after it)
    gap = scene.measure()["punch_gap"]
    for _ in punch_steps(scene):
        state = scene.measure()
        rows.append((1 - state["punch_gap"] / gap, state["density"], scene.relaxation["jammed"]))
        gap = state["punch_gap"]
    strains = np.array([r[0] for r in rows])
    jammed = np.array([r[2] for r in rows])
    # What each step should have taken, from the jammed flag of the state it started from: the fine increment
    # after an unjammed state (and at the first step), else the last one grown by the ramp, up to the nominal.
    expected, last = [], None
    for k in range(len(rows)):
        last = 1e-3 if k == 0 or not jammed[k - 1] else min(1.6e-2, last * settings.jamming_ramp)
        expected.append(last)
    assert np.allclose(strains[:-1], expected[:-1], rtol=1e-9)  # the last step is clipped to rho_max
    assert strains[-1] <= expected[-1] * (1 + 1e-9)
    onset = np.nonzero(~jammed)[0][-1] + 1  # first state of the final jammed stretch
    assert np.count_nonzero(np.isclose(strains[onset + 1:onset + 12], 1.6e-2)) == 0  # ten ramp steps first
    assert np.isclose(strains[onset + 13], 1.6e-2) and jammed[onset:].all()
    assert (~jammed[:onset]).sum() > 50  # unjammed fine steps before the onset: the schedule's point
    with h5py.File(out, "r") as f:
        assert f["parameters"].attrs["jamming_increment"] == 1e-3
        assert f["parameters"].attrs["jamming_span"] == 0.0
        assert f["parameters"].attrs["jamming_ramp"] == pytest.approx(10 ** 0.1, rel=1e-15)
