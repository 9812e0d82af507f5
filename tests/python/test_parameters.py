"""Each engine parameter is declared once, in C++ (core/Parameters.hpp): its name, default, range and doc. The
bound Params, the Python engines, the range checks, the CLI options, the compaction settings and the
recording's /parameters all derive from that declaration, so they cannot disagree."""
from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)

from compacta import cli, presets  # noqa: E402
from compacta.cli import dispatch  # noqa: E402
from compacta.settings import COMPACTION_DEFAULTS, ENGINE_SETTINGS, CompactionSettings, setting_declaration  # noqa: E402

# Each engine with the arguments it cannot do without.
ENGINES = {
    compacta.PunchController: {},
    compacta.PunchWithdrawal: {"step": 1e-6},
    compacta.IsotropicCompression: {"strain": 1e-3},
    compacta.NeighbourCollider: {},
    compacta.NewtonRelaxation: {},
    compacta.FireRelaxation: {},
    compacta.LbfgsRelaxation: {},
    compacta.GradientFlowRelaxation: {},
}


@pytest.mark.parametrize("engine", ENGINES, ids=lambda e: e.__name__)
def test_every_field_is_declared_once_with_the_default_of_the_struct(engine):
    declared = engine.Params.declaration()
    names = [d["name"] for d in declared]
    assert len(names) == len(set(names))
    assert set(names) == {n for n in dir(engine.Params) if not n.startswith("_") and n != "declaration"}
    fresh = engine.Params()
    for d in declared:
        assert getattr(fresh, d["name"]) == d["default"], d["name"]
        assert d["doc"] and getattr(engine.Params, d["name"]).__doc__.startswith(d["doc"]), d["name"]
    # The class's docstring lists every parameter with its default, from the same declaration.
    for d in declared:
        assert f"    {d['name']} (" in engine.__doc__, d["name"]


@pytest.mark.parametrize("engine", ENGINES, ids=lambda e: e.__name__)
def test_a_script_engine_built_with_no_keyword_has_the_declared_defaults(engine):
    built = engine(**ENGINES[engine])
    for d in engine.Params.declaration():
        expected = ENGINES[engine].get(d["name"], d["default"])
        assert getattr(built.params, d["name"]) == expected, d["name"]
        if d["name"] != "skin":  # the collider's skin property is the skin in use (0 resolves to 0.3 R)
            assert getattr(built, d["name"]) == expected, d["name"]


def _outside(d):
    """Values just outside a declared range (or choices), each of which the engine must refuse."""
    if "choices" in d:
        return ["no-such-" + d["choices"][0]]
    if d["type"] == "bool":
        return []
    values = [math.nan]
    if math.isfinite(d["low"]):
        values.append(d["low"] if d["low_open"] else d["low"] - (1 if d["type"] == "int" else 1e-9 * max(1, abs(d["low"]))))
    if math.isfinite(d["high"]):
        values.append(d["high"] if d["high_open"] else d["high"] + (1 if d["type"] == "int" else 1e-9 * abs(d["high"])))
    return [v for v in values if d["type"] == "float" or not (isinstance(v, float) and math.isnan(v))]


@pytest.mark.parametrize("engine", ENGINES, ids=lambda e: e.__name__)
def test_the_range_checks_are_the_declaration(engine):
    checked = 0
    for d in engine.Params.declaration():
        for value in _outside(d):
            given = dict(ENGINES[engine], **{d["name"]: int(value) if d["type"] == "int" else value})
            with pytest.raises(ValueError, match=d["name"]):
                engine(**given)
            checked += 1
    assert checked >= 2


def test_the_cli_and_the_settings_take_the_declared_defaults():
    args = dispatch._parser().parse_args(["compact"])
    defaults = CompactionSettings()
    for name in ENGINE_SETTINGS:
        declared = COMPACTION_DEFAULTS.get(name, setting_declaration(name)["default"])
        assert getattr(args, name) == getattr(defaults, name) == declared, name
    # The punch's own defaults are the settings': a scene script's punch takes compact's path.
    punch = compacta.PunchController()
    for name, (engine, field) in ENGINE_SETTINGS.items():
        if engine is compacta.PunchController and name != "rho_max":
            assert getattr(punch.params, field) == getattr(defaults, name), name


def _parameters(path):
    with h5py.File(path, "r") as f:
        return {k: (v.decode() if isinstance(v, bytes) else v.tolist() if isinstance(v, np.ndarray) else v)
                for k, v in f["parameters"].attrs.items()}


def test_a_scene_script_and_compact_record_the_same_parameters(tmp_path):
    n, diameter, radius, rho_max = 60, 2.6e-3, 220e-6, 0.6
    compact = tmp_path / "compact.h5"
    assert cli.main(["compact", "--n", str(n), "--diameter", str(diameter), "--radius", str(radius), "--rho-max",
                     str(rho_max), "--out", str(compact), "--quiet"]) == 0
    # The same settings from a script: the reference engines with their defaults.
    bed = presets.cached_deposit(n, diameter, radius)
    scene = compacta.Scene.die(bed, compacta.StorakersPlastic(kappa=245e9, m=5))
    script = tmp_path / "script.h5"
    scene.engines = [compacta.PunchController(until=compacta.density(rho_max), label="punch"),
                     compacta.NeighbourCollider(label="collider"), compacta.LbfgsRelaxation(label="relax"),
                     compacta.Hdf5Recorder(str(script), parameters={"preset": "custom"}, label="recorder")]
    while not scene["punch"].done:
        scene.advance()
    scene["recorder"].close()
    recorded, scripted = _parameters(compact), _parameters(script)
    assert recorded == scripted
    for name in ("strain_increment", "jamming_increment", "tol", "relaxation", "neighbours", "rho_max"):
        assert name in recorded, name
