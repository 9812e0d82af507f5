"""HookeElastic, the linear contact law (doc/contact-laws.md), in closed form: F = k gamma between two spheres
(energy k gamma^2 / 2, stiffness k, consistent by finite differences), F = k (2 delta) on a punch (the mirror
convention), a chain between punches solved to its uniform force, and `compacta compact --law hooke` whose
recording rebuilds the law, resumes bit for bit and analyses with the F ~ a^2 force exponent."""
import numpy as np
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("needs the compiled module _compacta", allow_module_level=True)

from compacta import cli  # noqa: E402
from compacta.resume import copy_complete_records, law_of  # noqa: E402
from compacta.analysis import analyze  # noqa: E402

K = 3.7e4  # [N/m]
R = 220e-6


def test_two_spheres_in_closed_form():
    ri, rj = R, 0.6 * R
    law = compacta.HookeElastic(k=K).pair(ri, rj)
    rbar = ri * rj / (ri + rj)
    gamma = np.array([1e-9, 1e-6, 1e-4, 1e-2, 0.2]) * R
    assert law.exponent == 1.0
    np.testing.assert_array_equal(law.force(gamma), K * gamma)  # exactly: C gamma^1
    np.testing.assert_allclose(law.energy(gamma), 0.5 * K * gamma**2, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(law.stiffness(gamma), np.full(gamma.size, K))
    np.testing.assert_allclose(law.contact_radius(gamma) ** 2, rbar * gamma, rtol=1e-14, atol=0)
    for off in (0.0, -1e-6 * R):
        assert law.force(off) == law.energy(off) == law.stiffness(off) == law.contact_radius(off) == 0.0
    h = 1e-6 * gamma
    np.testing.assert_allclose((law.force(gamma + h) - law.force(gamma - h)) / (2 * h), law.stiffness(gamma),
                               rtol=1e-8)
    np.testing.assert_allclose((law.energy(gamma + h) - law.energy(gamma - h)) / (2 * h), law.force(gamma),
                               rtol=1e-8)
    # The spring constant is the same for every pair of radii.
    assert compacta.HookeElastic(k=K).pair(3 * R, 0.1 * R).force(1e-3 * R) == K * 1e-3 * R


def test_two_spheres_in_a_scene():
    scene = compacta.Scene()
    gamma = 2e-3 * R
    scene.add_spheres([[0, 0, 0], [0, 0, 2 * R - gamma]], [R, R])
    scene.set_law(compacta.HookeElastic(k=K))
    scene.engines = [compacta.NeighbourCollider()]
    scene.run(1)
    pairs = scene.pair_contacts()
    assert pairs["force"].tolist() == pytest.approx([K * gamma], rel=1e-12)
    assert pairs["contact_radius"].tolist() == pytest.approx([np.sqrt(0.5 * R * gamma)], rel=1e-12)


def test_sphere_on_a_punch_takes_the_mirror_convention():
    scene = compacta.Scene()
    punch = scene.add_plane("lower_punch", (0, 0, 0), (0, 0, 1))
    delta = 1e-3 * R
    scene.add_spheres([[0, 0, R - delta]], [R])
    scene.set_law(compacta.HookeElastic(k=K))
    wall = compacta._compacta.wall_law(scene, R, punch)
    assert wall.force(2 * delta) == K * 2 * delta and wall.area_factor == pytest.approx(0.5 * R, rel=1e-15)
    scene.engines = [compacta.NeighbourCollider()]
    scene.run(1)
    contact = scene.wall_contacts()
    assert contact["force"].tolist() == pytest.approx([2 * K * delta], rel=1e-9)
    assert contact["overlap"].tolist() == pytest.approx([2 * delta], rel=1e-9)


@pytest.mark.parametrize("relax", [compacta.NewtonRelaxation, compacta.LbfgsRelaxation, compacta.FireRelaxation])
def test_a_chain_between_punches_carries_one_force(relax):
    """N spheres (radii R_i) on the axis between punches a gap H apart: every contact carries one force F.
    Each pair overlaps F/k and each punch contact 2 delta = F/k (mirror convention), so
    sum 2 R_i - H = (N - 1) F/k + 2 F/(2k) = N F/k: F = k (sum 2 R_i - H) / N, whatever the radii."""
    radii = R * np.array([1.0, 0.7, 1.3, 0.9, 1.1])
    compression = 0.02 * R
    height = 2 * radii.sum() - compression
    scene = compacta.Scene()
    scene.add_plane("lower_punch", (0, 0, 0), (0, 0, 1))
    scene.add_plane("upper_punch", (0, 0, height), (0, 0, -1))
    centres = np.cumsum(2 * radii) - radii  # touching, then squeezed affinely into the gap
    scene.add_spheres(np.column_stack([np.zeros(5), np.zeros(5), centres * height / (2 * radii.sum())]), radii)
    scene.set_law(compacta.HookeElastic(k=K))
    scene.engines = [compacta.NeighbourCollider(), relax(tol=1e-10)]
    scene.run(1)
    force = K * compression / radii.size
    assert scene.pair_contacts()["force"] == pytest.approx(np.full(4, force), rel=1e-8)
    assert scene.wall_contacts()["force"] == pytest.approx(np.full(2, force), rel=1e-8)
    # The centres: the first sits F/(2k) into the lower punch, each next one 2 R_i - F/k further.
    expected = radii[0] - force / (2 * K) + np.concatenate([[0], np.cumsum(radii[:-1] + radii[1:] - force / K)])
    np.testing.assert_allclose(scene.positions[:, 2], expected, rtol=0, atol=1e-9 * R)


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("hooke") / "hooke.h5"
    assert cli.main(["compact", "--n", "80", "--diameter", "2.2e-3", "--radius", str(R), "--law", "hooke",
                     "--k", str(K), "--strain-increment", "2e-2", "--jamming-increment", "0", "--rho-max", "0.68",
                     "--quiet", "--out", str(path)]) == 0
    return path


def test_compact_records_the_law_and_resumes(recording, tmp_path):
    with compacta.open(recording) as rec:
        assert rec.parameters["law"] == "hooke" and rec.parameters["spring_constant"] == K
        law = law_of(rec)
        assert isinstance(law, compacta.HookeElastic) and law.k == K
        assert rec.observable("jammed")[-1] == 1 and rec.observable("sigma_upper")[-1] > 0
        full, last = len(rec), rec.positions(len(rec) - 1)
        forces = rec.pair_contacts(len(rec) - 1)["force"]
    assert forces.max() > 0
    cut = tmp_path / "cut.h5"
    copy_complete_records(str(recording), str(cut), full // 2, {})
    assert cli.main(["resume", str(cut), "--quiet"]) == 0
    with compacta.open(cut) as rec:
        assert len(rec) == full and (rec.positions(full - 1) == last).all()


def test_the_analysis_takes_the_force_exponent_of_f_proportional_to_a_squared(recording):
    settings = analyze(recording, states=[]).json["settings"]
    assert settings["m"] is None and settings["q"] == 1.5  # m -> infinity: q = 3/(2 + 1/m) = 3/2
