"""FireRelaxation, LbfgsRelaxation and GradientFlowRelaxation through the Python package: on a 150-sphere ballistic bed,
deep in the jammed regime, one punch increment relaxed by FIRE, by L-BFGS and by the Newton solver from the
same Newton-converged state gives the same punch pressure and the same minimum; their statistics; their
errors."""
from __future__ import annotations

import numpy as np
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)

from compacta import packing  # noqa: E402

R = 220e-6
D = 12 * R
TOL = 1e-6
RHO = 0.72        # Newton-converged starting state: well past jamming onset (~0.54 for this bed)
STRAIN = 1e-2      # punch steps to the starting state
INCREMENT = 2e-3   # the compared increment
# Both solvers stop at |r|_inf / f_mean <= 1e-6, so the punch pressures of the same minimum differ by about
# that much. Near onset (rho ~ 0.66) the two land in different minima (0.7 % apart), which is why the
# comparison starts deep in the jammed regime. Even there an increment of 1e-2 can end in either of two
# minima 2.3e-4 apart in sigma: the summation order of |F| in FIRE's mixing step was enough to switch
# FIRE from one to the other. The smaller increment leaves one minimum within reach.
PRESSURE_RTOL = 1e-5


def _law():
    return compacta.StorakersPlastic(kappa=245e9, m=5)


@pytest.fixture(scope="module")
def start():
    """The bed compacted by 1 % strain steps to rho = 0.72 with Newton at tol 1e-6 (about 3 s)."""
    bed = packing.deposit(150, D, R, seed=3)
    scene = compacta.Scene.die(bed, law=_law())
    scene.engines = [compacta.PunchController(strain_increment=STRAIN, jamming_increment=0, until=compacta.density(RHO),
                                              label="punch"),
                     compacta.NeighbourCollider(),
                     compacta.NewtonRelaxation(tol=TOL, max_iterations=1000)]
    scene.run_until(lambda s: s["punch"].done, max_steps=500)
    assert scene.relaxation["jammed"]
    return bed, scene.positions.copy(), scene.measure()["upper_punch_z"]


def _one_increment(start, relax):
    bed, positions, top = start
    scene = compacta.Scene.die(bed, law=_law(), upper_punch_z=top)
    scene.positions = positions
    scene.engines = [compacta.PunchController(strain_increment=INCREMENT, jamming_increment=0, label="punch"),
                     compacta.NeighbourCollider(), relax]
    scene.run(1)
    return scene


@pytest.fixture(scope="module")
def both(start):
    return (_one_increment(start, compacta.FireRelaxation(tol=TOL, label="relax")),
            _one_increment(start, compacta.NewtonRelaxation(tol=TOL, label="relax")))


def test_fire_and_newton_give_the_same_punch_pressure(both):
    fire, newton = both
    mf, mn = fire.measure(), newton.measure()
    assert mf["density"] == pytest.approx(mn["density"], rel=1e-14)
    assert mf["density"] > RHO
    assert mf["sigma_upper"] == pytest.approx(mn["sigma_upper"], rel=PRESSURE_RTOL)
    assert mf["sigma_lower"] == pytest.approx(mn["sigma_lower"], rel=PRESSURE_RTOL)
    # The same minimum, not merely the same pressure: the same positions up to a rotation about the die
    # axis (an exact zero mode of the energy, along which FIRE's dynamics may drift by ~1e-3 R).
    assert _distance_up_to_axial_rotation(fire.positions, newton.positions) < 1e-5 * R


def test_lbfgs_and_newton_reach_the_same_minimum(start, both):
    lbfgs, newton = _one_increment(start, compacta.LbfgsRelaxation(tol=TOL, label="relax")), both[1]
    ml, mn = lbfgs.measure(), newton.measure()
    assert ml["sigma_upper"] == pytest.approx(mn["sigma_upper"], rel=PRESSURE_RTOL)
    assert ml["sigma_lower"] == pytest.approx(mn["sigma_lower"], rel=PRESSURE_RTOL)
    assert _distance_up_to_axial_rotation(lbfgs.positions, newton.positions) < 1e-5 * R
    st = lbfgs.relaxation
    assert st["converged"] and st["jammed"] and st["residual"] <= TOL
    assert st["energy_evaluations"] > st["iterations"] > 0  # line searches included
    assert st["linear_solves"] == st["cg_iterations"] == 0
    assert len(lbfgs.pair_contacts()["force"]) == len(newton.pair_contacts()["force"])


def test_gradient_flow_reaches_newtons_minimum(start, both):
    """Deep in the jammed regime a small increment leaves one minimum within reach: the overdamped reference
    path (compacta.GradientFlowRelaxation) ends in it too."""
    flow, newton = _one_increment(start, compacta.GradientFlowRelaxation(tol=TOL, label="relax")), both[1]
    assert flow.measure()["sigma_upper"] == pytest.approx(newton.measure()["sigma_upper"], rel=PRESSURE_RTOL)
    assert _distance_up_to_axial_rotation(flow.positions, newton.positions) < 1e-5 * R
    st = flow.relaxation
    assert st["converged"] and st["jammed"] and st["residual"] <= TOL
    assert st["energy_evaluations"] > st["iterations"] > 0  # rejected steps included
    assert st["linear_solves"] == st["cg_iterations"] == 0


@pytest.mark.parametrize("kwargs, error, text", [
    ({"dt_scale": 1.5}, ValueError, "dt_scale"),
    ({"max_step": 0.0}, ValueError, "max_step"),
    ({"max_iterations": 1.5}, TypeError, "max_iterations"),
])
def test_gradient_flow_bad_parameters(kwargs, error, text):
    with pytest.raises(error, match=text):
        compacta.GradientFlowRelaxation(**kwargs)


def _distance_up_to_axial_rotation(a, b):
    """Largest |R(theta) a_i - b_i| for the rotation theta about z that best maps a onto b (least squares)."""
    za, zb = a[:, 0] + 1j * a[:, 1], b[:, 0] + 1j * b[:, 1]
    rotation = np.exp(1j * np.angle(np.vdot(za, zb)))
    return max(np.abs(rotation * za - zb).max(), np.abs(a[:, 2] - b[:, 2]).max())


def test_fire_reports_like_newton(both):
    fire, newton = both
    st = fire.relaxation
    assert st["converged"] and st["jammed"]
    assert st["residual"] <= TOL
    assert st["iterations"] > 0
    assert st["energy_evaluations"] > st["iterations"]  # one per step, and the first
    assert st["linear_solves"] == st["cg_iterations"] == 0
    assert st["factor_seconds"] == 0.0
    newton_stats = newton.relaxation  # CHOLMOD: one factorization per linear solve, no CG iterations
    assert newton_stats["linear_solves"] >= newton_stats["iterations"] > 0 and newton_stats["cg_iterations"] == 0
    assert newton_stats["energy_evaluations"] > newton_stats["iterations"]
    assert st["seconds"] >= st["assembly_seconds"] + st["collider_seconds"]
    assert st["mean_force"] == pytest.approx(newton.relaxation["mean_force"], rel=PRESSURE_RTOL)
    assert len(fire.pair_contacts()["force"]) == len(newton.pair_contacts()["force"])


def test_fire_budget_is_automatic_unless_given():
    """No max_iterations: the engine takes max(1 000 000, 25 N) FIRE steps for the bed it relaxes."""
    assert compacta.FireRelaxation().max_iterations is None
    assert compacta.FireRelaxation(max_iterations=7).max_iterations == 7
    assert compacta.FireRelaxation.automatic_budget(1000) == 1000000
    assert compacta.FireRelaxation.automatic_budget(50000) == 1250000


def test_stall_windows_are_automatic_unless_given():
    """No stall_window: max(20 000, 2 N) iterations without progress end a solve (FIRE and L-BFGS)."""
    assert compacta.FireRelaxation().stall_window is None
    assert compacta.FireRelaxation(stall_window=500).stall_window == 500
    assert compacta.FireRelaxation.automatic_stall_window(1000) == 20000
    assert compacta.FireRelaxation.automatic_stall_window(39914) == 79828
    assert compacta.LbfgsRelaxation().max_iterations is None
    assert compacta.LbfgsRelaxation.automatic_budget(50000) == 1250000


def test_fire_convergence_error_on_a_tiny_budget(start):
    with pytest.raises(compacta.ConvergenceError):
        _one_increment(start, compacta.FireRelaxation(tol=TOL, max_iterations=3))


@pytest.mark.parametrize("kwargs, error, text", [
    ({"tol": 2.0}, ValueError, "tol"),
    ({"f_dec": 1.5}, ValueError, "f_dec"),
    ({"dt_max_factor": 50.0}, ValueError, "dt_max_factor"),
    ({"max_iterations": 0}, ValueError, "max_iterations"),
    ({"max_iterations": 2.5}, TypeError, "max_iterations"),
])
def test_fire_bad_parameters(kwargs, error, text):
    with pytest.raises(error, match=text):
        compacta.FireRelaxation(**kwargs)


@pytest.mark.parametrize("kwargs, error, text", [
    ({"tol": 0.0}, ValueError, "tol"),
    ({"memory": 0}, ValueError, "memory"),
    ({"memory": 2.0}, TypeError, "memory"),
    ({"armijo": 0.9}, ValueError, "armijo"),
    ({"max_step": 3.0}, ValueError, "max_step"),
    ({"stall_window": 0}, ValueError, "stall_window"),
])
def test_lbfgs_bad_parameters(kwargs, error, text):
    with pytest.raises(error, match=text):
        compacta.LbfgsRelaxation(**kwargs)


def test_lbfgs_convergence_error_on_a_tiny_budget(start):
    with pytest.raises(compacta.ConvergenceError, match="L-BFGS"):
        _one_increment(start, compacta.LbfgsRelaxation(tol=TOL, max_iterations=2))


def test_fire_needs_a_collider(start):
    bed, positions, top = start
    scene = compacta.Scene.die(bed, law=_law(), upper_punch_z=top)
    scene.positions = positions
    scene.engines = [compacta.FireRelaxation()]
    with pytest.raises(compacta.InputError, match="collider"):
        scene.run(1)
