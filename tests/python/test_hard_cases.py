"""SPEC §7 hard cases through the `compacta compact` engine list (FIRE or L-BFGS, grid candidates), on a
150-sphere bed: compaction to rho = 0.97 at m = 1 and m = 17, a punch increment 10x the default, and increments 100x
smaller than the default through jamming onset, where the first contacts have F' = 0. Every state must meet
|r|_inf / f_mean <= tol by an independent check on the contact lists, or the run must stop with a
ConvergenceError; never a NaN. (Crystals, one particle, wall-only contacts, an empty die, duplicate centres,
rattlers and tiny iteration budgets are tested in tests/cpp and test_engine_scenes.py.)"""
from __future__ import annotations

import numpy as np
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)

from compacta import packing  # noqa: E402
from compacta.bed import Bed  # noqa: E402
from compacta.compaction import CompactionSettings, build_scene, collider_engine, relaxation_engine  # noqa: E402
from equilibrium import net_force_residual  # noqa: E402

R = 220e-6
D = 12 * R
TOL = 1e-9
DEFAULT_STRAIN = CompactionSettings().strain_increment


@pytest.fixture(scope="module")
def bed():
    return packing.deposit(150, D, R, seed=3)


def check_state(scene):
    """The state the step ended with is an equilibrium at TOL, with finite measures; returns sigma_up."""
    r = scene.relaxation
    assert r["converged"]
    measures = scene.measure()
    assert all(np.isfinite(v) for v in measures.values()), measures
    assert np.all(np.isfinite(scene.positions))
    residual = net_force_residual(scene, R)
    assert (residual is not None) == r["jammed"]
    if residual is not None:
        assert residual <= 1.01 * TOL
    return measures["sigma_upper"]


def compact(scene):
    """Advance to the punch's target; the sigma_up and jammed flag of every state."""
    sigma, jammed = [], []
    while not scene["punch"].done:
        if not scene.advance():
            break
        sigma.append(check_state(scene))
        jammed.append(scene.relaxation["jammed"])
    return np.array(sigma), np.array(jammed)


@pytest.mark.parametrize("relaxation", ["fire", "lbfgs"])
@pytest.mark.parametrize("m", [1.0, 17.0])
def test_compaction_to_097_converges_at_every_step(bed, m, relaxation):
    scene = build_scene(bed, compacta.StorakersPlastic(kappa=245e9, m=m),
                        CompactionSettings(rho_max=0.97, relaxation=relaxation))
    sigma, jammed = compact(scene)
    assert scene.measure()["density"] == pytest.approx(0.97)
    assert scene.relaxation["max_overlap_ratio"] > 0.3  # overlaps of a third of the radius: a hard case indeed
    loaded = sigma[jammed]
    assert loaded.size >= 20 and np.all(loaded > 0)
    # Past jamming the punch pressure rises over the run; a single step may drop in a rearrangement (on the
    # default path, m = 17 with FIRE: 3.2 % from rho = 0.901 to 0.916 on this 150-sphere bed), but the last ten
    # steps rise overall and drop at most once.
    assert loaded[-1] > 100 * loaded[0]
    steps = np.diff(loaded[-10:])
    assert loaded[-1] > loaded[-10] and np.count_nonzero(steps <= 0) <= 1


@pytest.mark.parametrize("relaxation", ["fire", "lbfgs"])
def test_an_increment_ten_times_the_default_converges_or_retries(bed, relaxation):
    scene = build_scene(bed, compacta.StorakersPlastic(kappa=245e9, m=5.0),
                        CompactionSettings(strain_increment=10 * DEFAULT_STRAIN, jamming_increment=0.0, rho_max=0.85,
                                           relaxation=relaxation))
    sigma, jammed = compact(scene)
    assert scene.measure()["density"] == pytest.approx(0.85)
    assert jammed[-1] and sigma[-1] > 0


@pytest.mark.parametrize("relaxation", ["fire", "lbfgs"])
def test_increments_a_hundred_times_smaller_through_jamming_onset(bed, relaxation):
    """The default increments find the first jammed step; from the state before it, increments 100x smaller
    cross the same density range and one default step more: the bed stays balanced through the first
    contacts (F' = 0 at onset), is unjammed before them and jammed at the end, with a pressure that rises."""
    law = compacta.StorakersPlastic(kappa=245e9, m=1.0)
    scene = build_scene(bed, law, CompactionSettings(rho_max=0.75, relaxation=relaxation, jamming_increment=0.0))
    before = None
    while scene.advance():
        check_state(scene)
        if scene.relaxation["jammed"]:
            break
        before = (scene.positions.copy(), scene.measure()["upper_punch_z"])
    assert before is not None and scene.relaxation["jammed"], "the bed did not jam from an unjammed state"
    scene.advance()  # one default step into the jammed range: the fine path's end
    check_state(scene)
    rho_end, sigma_end = scene.measure()["density"], scene.measure()["sigma_upper"]

    positions, punch_z = before
    settings = CompactionSettings(strain_increment=DEFAULT_STRAIN / 100, rho_max=rho_end, relaxation=relaxation)
    fine = compacta.Scene.die(Bed(positions, R, D), law, upper_punch_z=punch_z)
    fine.engines = [compacta.PunchController(strain_increment=settings.strain_increment, until=compacta.density(rho_end), label="punch"),
                    collider_engine(settings), relaxation_engine(settings)]
    sigma, jammed = compact(fine)
    # The two default steps shrank the gap by DEFAULT_STRAIN each; a hundredth of it takes ~200 steps.
    assert 195 <= fine.step <= 205
    assert fine.measure()["density"] == pytest.approx(rho_end)
    # Unjammed first, jammed for the last half of the default step. Close to onset a barely jammed state may
    # unjam again in the next increment's rearrangement (seen here: jammed for 2 of the first 100 steps).
    assert not jammed[0] and np.all(jammed[-50:])
    # Unjammed states: no overlap above the step's contact resolution (5 % of its strain, as gamma/(2R) and
    # delta/R), so at most every sphere pressing on the punch with the force F(2 delta) of that overlap.
    resolution = 0.05 * -np.log1p(-settings.strain_increment)  # of every step; the last one, clipped, less
    bound = bed.n * law.pair(R, R).force(2 * resolution * R) / (np.pi * (D / 2) ** 2)
    assert np.all(sigma[~jammed] <= bound) and bound < 1e-3 * sigma[-1]
    # Compression past onset raises the pressure. Its value is not compared with the default run's at the
    # same density: so close to onset the two paths jam at different densities (measured at the end: 17.8
    # MPa here against 34.0 MPa after the default steps).
    assert sigma[-1] > sigma[-50] > 0 and sigma_end > 0


def test_one_increment_onto_the_jamming_point_converges_within_a_stated_budget():
    """The hardest step of a compaction is the last unjammed one below the onset: a nearly isostatic network of
    overlaps that relaxes collectively (doc/physics.md, "The unjammed test and its threshold"). From the state
    before it (300 spheres, D = 3.5 mm, m = 1, the default schedule), that one fine increment meets the default
    unjammed test within 2 500 L-BFGS energy evaluations (1 302 measured); the solvers' own threshold 1e-9,
    which asks the same network to close below 1e-9 of a diameter, takes more than 2 500 (6 919 measured)."""
    bed = packing.deposit(300, 3.5e-3, R, seed=1)
    law = compacta.StorakersPlastic(kappa=245e9, m=1.0)
    scene = build_scene(bed, law, CompactionSettings(rho_max=0.66, unjammed_fraction=0.0))
    states = []
    while scene.advance():
        states.append((scene.positions.copy(), scene.measure()["upper_punch_z"], scene.relaxation["jammed"]))
        if len(states) > 1 and states[-1][2] and not states[-2][2]:  # the first jammed state
            break
    assert states[-1][2], "the bed did not jam"
    positions, upper, _ = states[-3]  # the state before the last unjammed step
    evaluations = {}
    for fraction in (0.05, 0.0):
        step = compacta.Scene.die(Bed(positions, R, 3.5e-3), law, upper_punch_z=upper)
        settings = CompactionSettings(unjammed_fraction=fraction, rho_max=0.66)
        step.engines = [compacta.PunchController(strain_increment=1e-3, unjammed_fraction=fraction, label="punch"),
                        collider_engine(settings), relaxation_engine(settings)]
        step.advance()
        assert step.relaxation["converged"] and not step.relaxation["jammed"]
        assert net_force_residual(step, R) is None  # no overlap above the step's threshold
        evaluations[fraction] = step.relaxation["energy_evaluations"]
    assert evaluations[0.05] <= 2500 < evaluations[0.0], evaluations
