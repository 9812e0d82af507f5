"""Engine parameters reach the C++ Params field of the same name: the Python engines set keywords on the
bound Params struct by field name, so a reordered or added field cannot take another's value, and the
defaults (tolerance, recorder fields) are the C++ ones, read by compaction.py and the CLI."""
from __future__ import annotations

import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)

from compacta.engines import params_fields  # noqa: E402

# Every field, each with a valid value that is not its default.
FIELD_VALUES = {
    compacta.NewtonRelaxation: dict(tol=2e-8, max_iterations=777, force_threshold=3e-9, max_step=0.04,
                                         linear_solver="cg", gauss_newton=True, min_shift=2e-10, line_search=False,
                                         fire_after=7),
    compacta.FireRelaxation: dict(tol=2e-8, max_iterations=12345, force_threshold=3e-9, max_step=0.04, n_min=6,
                                  f_inc=1.2, f_dec=0.4, alpha_start=0.15, f_alpha=0.98, dt_scale=0.09,
                                  dt_max_factor=12.0, dt_min_factor=0.03, initial_delay=21, stiffness_every=99,
                                  fire2=False, stall_window=23456),
    compacta.LbfgsRelaxation: dict(tol=2e-8, max_iterations=12345, force_threshold=3e-9, max_step=0.04, memory=5,
                                   armijo=2e-4, stall_window=23456),
    compacta.GradientFlowRelaxation: dict(tol=2e-8, max_iterations=1234567, force_threshold=3e-9, max_step=0.004,
                                          dt_scale=0.4, stiffness_every=9, stall_window=234567),
    compacta.NeighbourCollider: dict(skin=5e-5, search="triangulation", check_brute_force=True),
    compacta.PunchController: dict(strain_increment=0.02, double_ended=True, target_density=0.8, target_pressure=1e8,
                                   affine_predictor=False, adaptive=False, jamming_increment=2e-3, jamming_span=0.05,
                                   jamming_from=0.5, unjammed_fraction=0.2, jamming_ramp=1.5,
                                   jamming_restart=False),
    compacta.PunchWithdrawal: dict(step=1e-5, affine_predictor=False, adaptive=False),
}


@pytest.mark.parametrize("engine", FIELD_VALUES, ids=lambda e: e.__name__)
def test_every_keyword_reaches_the_field_of_its_name(engine):
    values = FIELD_VALUES[engine]
    fields = set(params_fields(engine))
    # The punch takes a step or a strain increment, not both; every other field is covered.
    assert fields - set(values) <= {"step"} and set(values) <= fields
    defaults = engine.Params()
    for key, value in values.items():
        assert getattr(defaults, key) != value, key
    got = engine(**values, label="x").params
    for key, value in values.items():
        assert getattr(got, key) == value, key


def test_positional_and_target_keywords():
    assert compacta.LbfgsRelaxation(3e-8).params.tol == 3e-8
    assert compacta.NeighbourCollider(4e-5).params.skin == 4e-5
    punch = compacta.PunchController(2e-6, until=[compacta.density(0.7), compacta.pressure(5e7)])
    assert punch.params.step == 2e-6 and not punch.in_jamming_schedule  # a fixed step takes no schedule
    assert (punch.params.target_density, punch.params.target_pressure) == (0.7, 5e7)
    iso = compacta.IsotropicCompression(2e-3, until=[compacta.packing_fraction(0.6), compacta.pressure(1e6)])
    assert (iso.params.strain, iso.params.target_packing_fraction, iso.params.target_pressure) == (2e-3, 0.6, 1e6)
    assert params_fields(compacta.IsotropicCompression) == ["strain", "target_packing_fraction", "target_pressure"]


def test_unknown_keywords_and_wrong_types_name_the_parameter():
    with pytest.raises(TypeError, match="unknown parameter 'dt_max'.*dt_max_factor"):
        compacta.FireRelaxation(dt_max=13.5)
    with pytest.raises(TypeError, match="LbfgsRelaxation: armijo cannot be 'small'"):
        compacta.LbfgsRelaxation(armijo="small")
    with pytest.raises(TypeError, match="fire_after"):
        compacta.NewtonRelaxation(fire_after=2.5)
    with pytest.raises(ValueError, match="search must be 'grid' or 'triangulation'"):
        compacta.NeighbourCollider(search="delaunay")


@pytest.mark.parametrize("name", ["QuasiStaticRelaxation", "RegularTriangulationCollider"])
def test_old_engine_names_are_gone(name):
    assert not hasattr(compacta, name) and not hasattr(compacta._compacta, name)


@pytest.mark.parametrize("engine, old", [(compacta.PunchController, dict(strain=1e-2)),
                                         (compacta.NeighbourCollider, dict(force_grid=True))])
def test_old_keywords_are_gone(engine, old):
    with pytest.raises(TypeError, match=f"unknown parameter '{next(iter(old))}'"):
        engine(**old)


def test_settings_and_cli_use_the_recorded_name_of_the_increment():
    import argparse
    from compacta.cli import compact
    from compacta.compaction import CompactionSettings
    assert not hasattr(CompactionSettings(), "strain")
    with pytest.raises(TypeError):
        CompactionSettings(strain=1e-2)
    parser = argparse.ArgumentParser()
    compact.add_parser(parser.add_subparsers())
    args = parser.parse_args(["compact", "--strain-increment", "8e-3"])
    assert args.strain_increment == 8e-3
    with pytest.raises(SystemExit):
        parser.parse_args(["compact", "--increment", "8e-3"])


def test_recorder_and_deposition_params_are_set_by_name(tmp_path):
    path = str(tmp_path / "r.h5")
    rec = compacta.Hdf5Recorder(path, ["punch", "solver"], every=3, parameters={"a": 1.5, "b": "text"})
    assert (rec.params.path, rec.params.fields) == (path, ["punch", "solver"])
    assert (rec.params.numbers, rec.params.texts) == ({"a": 1.5}, {"b": "text"})
    with pytest.raises(ValueError, match="another recorder of this process already writes"):
        compacta.Hdf5Recorder(path, parameters={"a": 2.0})  # the file, not a parameter's name, is the key
    assert compacta.Hdf5Recorder(str(tmp_path / "s.h5")).params.fields == list(compacta._compacta.RECORDER_FIELDS)
    params = compacta._compacta.BallisticDeposition.Params()
    assert params_fields(compacta._compacta.BallisticDeposition) == sorted(
        ["count", "die_diameter", "radius", "seed", "radius_spread", "radius_distribution"])
    params.count, params.die_diameter, params.radius, params.seed = 5, 3e-3, 2.2e-4, 7
    direct = compacta._compacta.ballistic_deposition(params)["positions"]
    bed = compacta.packing.deposit(5, 3e-3, 2.2e-4, seed=7)
    assert (direct == bed.positions).all() and bed.seed == 7
    assert compacta.packing.deposit(5, 3e-3, 2.2e-4).seed == compacta._compacta.BallisticDeposition.Params().seed


def test_defaults_are_written_once_in_cpp():
    import argparse
    from compacta import laws
    from compacta.cli import compact
    from compacta.compaction import CompactionSettings, law_from
    tol = compacta._compacta.DEFAULT_TOLERANCE
    for engine in (compacta.NewtonRelaxation, compacta.FireRelaxation, compacta.LbfgsRelaxation):
        assert engine.Params().tol == tol and engine().tol == tol
    assert CompactionSettings().tol == tol
    parser = argparse.ArgumentParser()
    compact.add_parser(parser.add_subparsers())
    assert parser.parse_args(["compact"]).tol == tol
    # Every compact default is the CompactionSettings / law_from / deposition one, and --help shows it.
    args, settings = parser.parse_args(["compact"]), CompactionSettings()
    for name in ("strain_increment", "rho_max", "tol", "linear_solver", "relaxation", "neighbours"):
        assert getattr(args, name) == getattr(settings, name), name
    for name in laws.names():  # every law's parameters are options, with the law's defaults
        for keyword, default in laws.defaults(name).items():
            assert getattr(args, keyword) == default, keyword
    assert law_from(args.law, **laws.values_from(args.law, args)).__class__ is laws.law_class(laws.DEFAULT_LAW)
    compact.bed_options(args)  # --seed (as --n, --diameter, --radius) gets its default once no bed is named
    assert args.seed == compacta._compacta.BallisticDeposition.Params().seed
    text = " ".join(parser._subparsers._group_actions[0].choices["compact"].format_help().split())
    assert f"(default {settings.strain_increment:g};" in text and f"(default {settings.relaxation})" in text
    assert CompactionSettings().fields == tuple(compacta._compacta.RECORDER_FIELDS)
