"""compacta.laws, the registry of contact laws: every registered law gets a generated class (keywords, defaults,
ranges, repr), `compacta compact --law NAME` with its options, a recording from which the law is rebuilt, and
`compacta resume` of that recording; unknown laws, keywords and attributes are errors naming them."""
import math

import h5py
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("needs the compiled module _compacta", allow_module_level=True)

from compacta import cli, laws, validation  # noqa: E402
from compacta.compaction import CompactionSettings, build_scene, law_from  # noqa: E402
from compacta.presets import cached_deposit  # noqa: E402
from compacta.recording import RecordingError  # noqa: E402
from compacta.resume import copy_complete_records  # noqa: E402

NAMES = laws.names()
R = 220e-6
# 60 spheres past jamming in a few coarse steps: about a second per law.
BED = ["--n", "60", "--diameter", "2e-3", "--radius", str(R), "--seed", "3"]
RUN = ["--strain-increment", "2e-2", "--jamming-increment", "0", "--rho-max", "0.66", "--quiet"]


def test_the_registry_holds_the_study_laws():
    assert {"hertz", "storakers"} <= set(NAMES) and laws.DEFAULT_LAW in NAMES
    assert laws.law_class("hertz") is compacta.HertzElastic and laws.law_class("storakers") is compacta.StorakersPlastic
    for name in NAMES:  # compacta exports every law class, and each declares one stiffness scale first
        assert getattr(compacta, laws.describe(name)["class"]) is laws.law_class(name)
        assert any(p["stiffness"] for p in laws.parameters(name)), name


@pytest.mark.parametrize("name", NAMES)
def test_the_generated_class(name):
    cls, defaults = laws.law_class(name), laws.defaults(name)
    law = cls()
    assert type(law).name == name == laws.name_of(law)
    assert {k: getattr(law, k) for k in defaults} == defaults
    assert law.stiffness == next(p["default"] for p in laws.parameters(name) if p["stiffness"])
    again = eval(repr(law), vars(compacta))  # the repr builds the same law
    assert repr(again) == repr(law) and type(again) is cls
    pair = law.pair(R, R)
    assert pair.coefficient > 0 and pair.force(1e-3 * R) > 0 and pair.force(-1e-3 * R) == 0
    # positional arguments in declaration order, keywords by name
    values = [2 * v if p["stiffness"] else v for v, p in zip(defaults.values(), laws.parameters(name))]
    assert repr(cls(*values)) == repr(cls(**dict(zip(defaults, values))))
    first = next(iter(defaults))
    for bad_call, message in ((lambda: cls(rigidity=1.0), "rigidity"),
                              (lambda: cls(*values, 1.0), "positional"),
                              (lambda: cls(values[0], **{first: values[0]}), first),
                              (lambda: cls(**{first: "stiff"}), first)):
        with pytest.raises(TypeError, match=message):
            bad_call()
    with pytest.raises(TypeError, match="rigidity"):
        laws.make(name, rigidity=1.0)


@pytest.mark.parametrize("name", NAMES)
def test_every_parameter_is_checked_against_its_declared_range(name):
    for p in laws.parameters(name):
        outside = [p["low"] if not p["low_included"] else p["low"] - 1.0, math.nan, math.inf]
        if math.isfinite(p["high"]):
            outside.append(p["high"] + 1.0)
        for value in outside:
            with pytest.raises(compacta.InputError, match=p["keyword"]):
                laws.make(name, **{p["keyword"]: value})
            options = type("Options", (), {**laws.defaults(name), p["keyword"]: value})
            with pytest.raises(ValueError, match=f"--{p['keyword']}"):
                validation.law(name, options, radius=R)
        options = type("Options", (), laws.defaults(name))
        validation.law(name, options, radius=R)  # the defaults pass


def test_an_unknown_law_is_named():
    with pytest.raises(ValueError, match="'rubber'.*'hertz'"):
        law_from("rubber")
    with pytest.raises(TypeError, match="law must be a contact law"):
        laws.name_of("hertz")
    with pytest.raises(TypeError, match="unloading"):
        compacta.StorakersPlastic(unloading=compacta.HertzElastic())


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """One small compaction per registered law through `compacta compact --law NAME`, with the law's defaults."""
    folder = tmp_path_factory.mktemp("laws")
    paths = {}
    for name in NAMES:
        paths[name] = folder / f"{name}.h5"
        assert cli.main(["compact", *BED, "--law", name, *RUN, "--out", str(paths[name])]) == 0
    return paths


@pytest.mark.parametrize("name", NAMES)
def test_a_recording_rebuilds_its_law_and_resumes(recordings, tmp_path, name):
    with compacta.open(recordings[name]) as rec:
        law = laws.from_parameters(rec.parameters, rec.path)
        assert repr(law) == repr(laws.make(name))
        assert rec.parameters["law"] == name and len(rec) > 3
        assert rec.observable("jammed")[-1] == 1 and rec.observable("sigma_upper")[-1] > 0
        full = len(rec)
        last = rec.positions(full - 1)
    cut = tmp_path / "cut.h5"
    copy_complete_records(str(recordings[name]), str(cut), full - 2, {})
    assert cli.main(["resume", str(cut), "--quiet"]) == 0
    with compacta.open(cut) as rec:
        assert len(rec) == full and (rec.positions(full - 1) == last).all()  # L-BFGS resumes bit for bit


def test_recorded_parameters_that_are_missing_or_wrong_are_named(recordings, tmp_path):
    with compacta.open(recordings["hertz"]) as rec:
        parameters = dict(rec.parameters)
    for change, message in (({"law": "rubber"}, "'rubber'"), ({"youngs_modulus": "hard"}, "youngs_modulus"),
                            ({"unloading": "elastic"}, "no unloading")):
        with pytest.raises(RecordingError, match=message):
            laws.from_parameters({**parameters, **change}, "run.h5", RecordingError)
    for attribute in ("law", "poisson_ratio"):
        with pytest.raises(RecordingError, match=f"'{attribute}'"):
            laws.from_parameters({k: v for k, v in parameters.items() if k != attribute}, "run.h5", RecordingError)
    # An unloading law's recording carries the unloading's attributes, and the law comes back with them.
    law = compacta.StorakersPlastic(kappa=1e9, m=3, unloading=compacta.ElasticUnloading(E=2e11, nu=0.25))
    path = tmp_path / "unloading.h5"
    scene = build_scene(cached_deposit(30, 2e-3, R, seed=3), law, CompactionSettings(rho_max=0.6), out=str(path))
    scene.advance()
    del scene  # closes the recording
    with h5py.File(path, "r") as f:
        recorded = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f["parameters"].attrs.items()}
    assert recorded["unloading"] == "elastic" and recorded["unloading_youngs_modulus"] == 2e11
    assert repr(laws.from_parameters(recorded)) == repr(law)
