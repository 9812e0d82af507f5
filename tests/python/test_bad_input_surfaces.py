"""Bad input, second table: what a hostile user tried on every surface after the first table held. Contradictory
options, numbers that overflow, output paths that are inputs or not files, damaged recordings whose damage only a
range check sees, scene scripts that raise anything at all or build impossible scenes, render, export, view and
campaign options, and the Python API. Each case must exit non-zero (or raise) with one line naming the problem,
no traceback, and leave its inputs as they were. Cases that run (a live writer, the viewer's HTTP answers,
legitimate tiny beds) follow the tables.

Most CLI cases call compacta.cli.main in-process, as test_bad_input.py does (its helpers are shared)."""
from __future__ import annotations

import json
import os
import shutil
import textwrap
import urllib.error
import urllib.request

import numpy as np
import pytest

compacta = pytest.importorskip("compacta")
if compacta._compacta is None:
    pytest.skip("the compiled module _compacta is not built", allow_module_level=True)
import h5py  # noqa: E402

from compacta import presets, validation  # noqa: E402
from test_bad_input import D, N, R, RHO, _case_paths, bed_and_recording, check_failure, digest, run_cli  # noqa: E402


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A bed file and a recording of it, with damaged variants that only range checks catch."""
    root = tmp_path_factory.mktemp("bad_surfaces")
    paths = bed_and_recording(root)
    paths["afile"] = str(root / "afile")
    with open(paths["afile"], "w") as f:
        f.write("x\n")

    def variant(name, source, edit):
        path = str(root / f"{name}.h5")
        shutil.copy(paths[source], path)
        with h5py.File(path, "r+") as f:
            edit(f)
        paths[name] = path

    with h5py.File(paths["rec"], "r") as f:
        counts = f["contacts/pair/count"][()]
    row_record = int(np.flatnonzero(np.cumsum(counts) > 5)[0])  # the record that holds pair row 5
    paths["row5_record"] = row_record

    def set_row(column, value):
        def edit(f):
            d = f[f"contacts/pair/{column}"]
            d[5] = value
        return edit

    def set_position(particle, value):
        def edit(f):
            d = f["particles/all/position/value"]
            v = d[-1]
            v[particle] = value(v)
            d[-1] = v
        return edit

    variant("rec_pair_i_negative", "rec", set_row("i", -7))
    variant("rec_pair_j_huge", "rec", set_row("j", 10 ** 6))
    variant("rec_bad_start", "rec", lambda f: f["contacts/pair/start"].__setitem__(3, 10 ** 9))
    variant("rec_far_position", "rec", set_position(0, lambda v: [1.0, 1.0, 1.0]))
    variant("rec_below_punch", "rec", set_position(3, lambda v: [v[3, 0], v[3, 1], -104.9]))
    variant("rec_coincident", "rec", set_position(1, lambda v: v[0]))
    variant("rec_m_text", "rec", lambda f: f["parameters"].attrs.__setitem__("m", "five"))
    variant("rec_nan_record", "rec", lambda f: f["particles/all/position/value"].__setitem__(
        (2, 3, 0), np.nan))

    path = str(root / "bed_radius_text.h5")
    shutil.copy(paths["bed"], path)
    with h5py.File(path, "r+") as f:
        f["compacta"].attrs["radius"] = "big"
    paths["bed_radius_text"] = path
    return paths


SHARED = ("bed", "rec", "text", "afile")
LONG_NAME = "a" * 300

# (case id, argv, words the error line must contain); {name} is a path of the files fixture.
CLI = [
    # compact: numbers, contradictions, outputs
    ("compact-diameter-exponent-negative", "compact --diameter -3e-3", ["die_diameter"]),
    ("compact-diameter-1e308", "compact --diameter 1e308", ["memory"]),
    ("compact-max-iterations-2**70", "compact --bed {bed} --max-iterations 1180591620717411303424",
     ["--max-iterations"]),
    ("compact-bed-with-n-and-diameter", "compact --bed {bed} --n 300 --diameter 5e-3", ["--bed", "--n", "--diameter"]),
    ("compact-bed-with-seed", "compact --bed {bed} --seed 4", ["--bed", "--seed"]),
    ("compact-preset-with-n", "compact --preset 6k --n 200", ["--preset", "--n"]),
    ("compact-cg-without-newton", "compact --bed {bed} --linear-solver cg", ["--linear-solver", "newton"]),
    ("compact-out-is-text", "compact --bed {bed} --out {text}", ["notes.txt", "not an HDF5 file"]),
    ("compact-out-name-too-long", "compact --bed {bed} --out {tmp}/" + LONG_NAME + ".h5", ["--out", "name"]),
    ("compact-bed-radius-text", "compact --bed {bed_radius_text}", ["bed_radius_text", "radius", "not a number"]),
    # deposit: the cache folder
    ("deposit-cache-dir-is-file", "deposit --n 20 --diameter 3mm --radius 220um --cache-dir {afile}",
     ["cache", "afile", "not a folder"]),
    ("deposit-cache-dir-proc", "deposit --n 20 --diameter 3mm --radius 220um --cache-dir /proc/compacta-x",
     ["cache", "/proc/compacta-x"]),
    # resume: damaged last records, overflow
    ("resume-max-iterations-2**70", "resume {rec} --rho-max 0.7 --max-iterations 1180591620717411303424",
     ["--max-iterations"]),
    ("resume-m-text", "resume {rec_m_text} --rho-max 0.7", ["rec_m_text", "parameters@m", "not a number"]),
    ("resume-far-position", "resume {rec_far_position} --rho-max 0.7", ["rec_far_position", "outside the die"]),
    ("resume-coincident", "resume {rec_coincident} --rho-max 0.7", ["rec_coincident", "spheres 0 and 1"]),
    ("resume-below-punch", "resume {rec_below_punch} --rho-max 0.7", ["rec_below_punch", "lower punch"]),
    # analyze: ranges and damage
    ("analyze-cutoff-1e308", "analyze {rec} --cutoff 1e308", ["--cutoff"]),
    ("analyze-cutoff-zero", "analyze {rec} --cutoff 0", ["--cutoff"]),
    ("analyze-states-far-negative", "analyze {rec} --states -99999", ["-99999", "out of range"]),
    ("analyze-m-text", "analyze {rec_m_text}", ["rec_m_text", "parameters@m"]),
    ("analyze-pair-index-huge", "analyze {rec_pair_j_huge}", ["rec_pair_j_huge", "contacts/pair/j"]),
    ("analyze-pair-start", "analyze {rec_bad_start}", ["rec_bad_start", "contacts/pair/start"]),
    ("analyze-far-position", "analyze {rec_far_position}", ["rec_far_position", "outside the die"]),
    # export and render
    ("export-records-text", "export {rec} --vtk {tmp}/vtk --records a,b", ["--records"]),
    ("export-vtk-is-file", "export {rec} --vtk {afile} --records 0", ["--vtk", "not a folder"]),
    ("export-vtk-proc", "export {rec} --vtk /proc/compacta-x --records 0", ["--vtk", "/proc"]),
    ("render-width-huge", "render {rec} --out {tmp}/r.png --width 1000000", ["--width"]),
    ("render-elevation-nan", "render {rec} --out {tmp}/r.png --width 100 --elevation nan", ["--elevation"]),
    ("render-rho-nan", "render {rec} --out {tmp}/r.png --width 100 --rho nan", ["rho", "finite"]),
    ("render-rho-five", "render {rec} --out {tmp}/r.png --width 100 --rho 5", ["rho", "outside"]),
    ("render-out-dev-full", "render {rec} --out /dev/full --width 100", ["--out", "not a regular file"]),
    ("render-out-directory", "render {rec} --out {dir} --width 100", ["--out", "directory"]),
    ("render-out-not-png", "render {rec} --out {tmp}/picture --width 100", ["--out", ".png"]),
    ("render-out-is-recording", "render {rec} --out {rec} --width 100", ["--out", "input"]),
    # view: the port and the host
    ("view-port-negative", "view {rec} --port -1", ["--port"]),
    ("view-port-70000", "view {rec} --port 70000", ["--port"]),
    # campaign: options
    ("campaign-workers-zero", "campaign run {tmp}/t.toml --out {tmp}/camp --workers 0", ["--workers"]),
    ("campaign-out-is-file", "campaign run {tmp}/t.toml --out {afile} --workers 1", ["--out", "not a folder"]),
    ("campaign-out-proc", "campaign run {tmp}/t.toml --out /proc/compacta-x --workers 1", ["--out", "/proc"]),
]


@pytest.mark.parametrize("case,args,expect", CLI, ids=[c[0] for c in CLI])
def test_cli_rejects(files, monkeypatch, case, args, expect):
    monkeypatch.setenv("COMPACTA_CACHE", os.path.join(files["tmp"], "cache"))
    (open(os.path.join(files["tmp"], "t.toml"), "w")).write(table())
    argv = _case_paths(files, args).split()
    outputs = []
    if argv[0] == "compact":
        argv.insert(1, "--quiet")
        if not any(a.startswith("--out") for a in argv):
            outputs = [os.path.join(files["tmp"], f"{case}.h5")]
            argv += ["--out", outputs[0]]
    before = {name: digest(files[name]) for name in SHARED}
    code, _, err = run_cli(argv)
    check_failure(code, err, expect, files, before, [])
    for path in outputs:
        assert not os.path.exists(path), f"{path} was written"
    assert not os.path.exists(os.path.join(files["tmp"], "r.png"))


def test_cache_variable_not_a_folder(files, monkeypatch):
    monkeypatch.setenv("COMPACTA_CACHE", "/dev/null")
    code, _, err = run_cli(["deposit", "--n", "20", "--diameter", "3mm", "--radius", "220um"])
    check_failure(code, err, ["cache", "/dev/null", "not a folder"], files, {}, [])


def table(extra_compaction: str = "", analysis: str = "", m: str = "[2]") -> str:
    return textwrap.dedent(f"""
        [campaign]
        name = "t"
        beds = ["tiny"]
        m = {m}
        [compaction]
        rho_max = {RHO}
        {extra_compaction}
        [analysis]
        {analysis}
        [bed.tiny]
        n = {N}
        die_diameter = {D}
        radius = {R}
    """)


CAMPAIGN_TABLES = [
    ("tol-nan", table("tol = nan"), ["[compaction] tol", "finite"]),
    ("eps-tol-negative", table(analysis="eps_tol = -1.0"), ["[analysis] eps_tol"]),
    ("cutoff-huge", table(analysis="cutoff = 1e308"), ["[analysis] cutoff"]),
    ("increment-half", table("strain_increment = 0.5"), ["[compaction] strain_increment"]),
]


@pytest.mark.parametrize("case,text,expect", CAMPAIGN_TABLES, ids=[c[0] for c in CAMPAIGN_TABLES])
def test_campaign_table_ranges(files, tmp_path, case, text, expect):
    """A campaign table goes through the checks of compact and analyze, before any run starts."""
    _dry_run_fails(files, tmp_path, text.encode(), expect)


def test_campaign_table_not_utf8(files, tmp_path):
    _dry_run_fails(files, tmp_path, b'[campaign]\nbeds = ["\xff\xfe"]\nm = [2]\n', ["t.toml", "UTF-8"])


def _dry_run_fails(files, folder, table_bytes, expect):
    """`compacta campaign run t.toml --dry-run` on this table fails with one line naming expect."""
    path = folder / "t.toml"
    path.write_bytes(table_bytes)
    code, _, err = run_cli(["campaign", "run", str(path), "--out", str(folder / "d"), "--dry-run"])
    check_failure(code, err, expect, files, {}, [])


def test_campaign_rho_max_below_rho0_names_the_setting(files, tmp_path, monkeypatch):
    """rho_max below the bed's rho0 is known only once the bed exists: the run fails saying so."""
    monkeypatch.setenv("COMPACTA_CACHE", str(tmp_path / "beds"))
    path = tmp_path / "t.toml"
    path.write_text(table().replace(f"rho_max = {RHO}", "rho_max = 0.3"))
    from compacta import campaign
    counts = campaign.run(str(path), str(tmp_path / "d"), workers=1, report=False, echo=open(os.devnull, "w"))
    assert counts["failed"] == 1
    (error,) = [json.loads(p.read_text()) for p in (tmp_path / "d" / "runs").glob("*.error.json")]
    message = error["error"]["message"] if "error" in error else json.dumps(error)
    assert "[compaction] rho_max 0.3 is not above the bed's initial density" in message


# ---- scene scripts -----------------------------------------------------------------------------------

SCRIPT_HEAD = textwrap.dedent(f"""
    import sys
    import numpy as np
    import compacta as cp
    BED = cp.packing.deposit(40, 10 * {R}, {R}, seed=1)
    LAW = cp.StorakersPlastic(kappa=245e9, m=5)
""")
RUN = ("S.engines = [cp.PunchController(strain_increment=1e-2, until=cp.density(0.5), label='punch'), "
       "cp.NeighbourCollider(), cp.LbfgsRelaxation()]; S.run(2)")

SCRIPTS = {  # body (one line after the head), words of the message; the message also names "<case>.py:<line>"
    "syntax-error": ("x = = 3", ["SyntaxError"]),
    "zero-division-raised": ("raise ZeroDivisionError('boom')", ["ZeroDivisionError", "boom"]),
    "zero-division": ("y = 1 / 0", ["ZeroDivisionError"]),
    "name-error": ("print(undefined_name)", ["NameError", "undefined_name"]),
    "module-not-found": ("import nonexistent_module_xyz", ["ModuleNotFoundError", "nonexistent_module_xyz"]),
    "assertion": ("assert False, 'my assertion'", ["AssertionError", "my assertion"]),
    "attribute": ("cp.no_such_attribute", ["AttributeError", "no_such_attribute"]),
    "index": ("[][3]", ["IndexError"]),
    "predicate-raises": ("S = cp.Scene.die(BED, LAW); S.engines = [cp.PunchController(strain_increment=1e-2, "
                         "until=cp.density(0.5)), cp.NeighbourCollider(), cp.LbfgsRelaxation()]; "
                         "S.run_until(lambda s: 1 / 0)", ["ZeroDivisionError"]),
    "engine-twice": ("S = cp.Scene.die(BED, LAW); P = cp.PunchController(strain_increment=1e-2); "
                     "S.engines = [P, cp.NeighbourCollider(), cp.LbfgsRelaxation()]; S.engines.append(P)",
                     ["same PunchController twice"]),
    "punch-without-relaxation": ("S = cp.Scene.die(BED, LAW); S.engines = [cp.PunchController(strain_increment=1e-2, "
                                 "until=cp.density(0.5)), cp.Hdf5Recorder('norelax.h5')]; S.run(1)",
                                 ["no relaxation"]),
    "relaxation-without-collider": ("S = cp.Scene.die(BED, LAW); S.engines = [cp.PunchController("
                                    "strain_increment=1e-2, until=cp.density(0.5)), cp.LbfgsRelaxation()]; S.run(1)",
                                    ["collider"]),
    "bed-sphere-outside-die": ("p = BED.positions.copy(); p[0] = [0.01, 0.0, 0.001]; "
                               "S = cp.Scene.die(cp.Bed(positions=p, radius=BED.radius, "
                               "die_diameter=BED.die_diameter), LAW)", ["Scene.die", "outside the die"]),
    "bed-coincident": ("p = BED.positions.copy(); p[1] = p[0]; S = cp.Scene.die(cp.Bed(positions=p, "
                       "radius=BED.radius, die_diameter=BED.die_diameter), LAW)", ["Scene.die", "spheres 0 and 1"]),
    "add-coincident": ("S = cp.Scene.die(BED, LAW); S.add_spheres(np.array([BED.positions[5]]), "
                       "np.array([BED.radius]))", ["add_spheres", "sphere 5"]),
    "add-outside": ("S = cp.Scene.die(BED, LAW); S.add_spheres(np.array([[0.05, 0.0, 0.001]]), "
                    "np.array([BED.radius]))", ["add_spheres", "outside the die"]),
    "recorder-over-script": ("cp.Hdf5Recorder(__file__)", ["scene script being run"]),
    "recorder-over-argv-script": ("cp.Hdf5Recorder(sys.argv[0])", ["scene script being run"]),
    "run-10**30": ("S = cp.Scene.die(BED, LAW); S.engines = [cp.NeighbourCollider()]; S.run(10 ** 30)", ["steps"]),
    "punch-nan": ("cp.PunchController(strain_increment=float('nan'))", ["strain_increment", "finite"]),
}


@pytest.mark.parametrize("case", sorted(SCRIPTS))
def test_scene_script_errors_are_one_line(files, tmp_path, monkeypatch, case):
    body, expect = SCRIPTS[case]
    line = SCRIPT_HEAD.count("\n") + 1
    _script_fails(files, monkeypatch, tmp_path / f"{case}.py", SCRIPT_HEAD + body + "\n",
                  [str(tmp_path / f"{case}.py")], expect + [f"{case}.py:{line}:"])
    assert not os.path.exists(tmp_path / "norelax.h5")


def test_script_argument_that_is_the_script(files, tmp_path, monkeypatch):
    """`compacta run die.py die.py`: a script that records into sys.argv[1] must not overwrite itself."""
    _script_fails(files, monkeypatch, tmp_path / "die.py", SCRIPT_HEAD + "cp.Hdf5Recorder(sys.argv[1])\n",
                  ["die.py", "die.py"], ["die.py:", "scene script being run"])


def _script_fails(files, monkeypatch, script, text, argv, expect):
    """Writes the scene script and runs `compacta run *argv` in its folder (no COMPACTA_DEBUG): one line naming
    expect, and the script left as it was."""
    script.write_text(text)
    before = digest(str(script))
    monkeypatch.chdir(script.parent)
    monkeypatch.delenv("COMPACTA_DEBUG", raising=False)
    code, _, err = run_cli(["run", *argv])
    check_failure(code, err, expect, files, {}, [])
    assert digest(str(script)) == before


def test_debug_variable_gives_the_traceback(tmp_path, monkeypatch):
    script = tmp_path / "boom.py"
    script.write_text("y = 1 / 0\n")
    monkeypatch.setenv("COMPACTA_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        run_cli(["run", str(script)])


# ---- the Python API ----------------------------------------------------------------------------------

def _open_and_read(path, k):
    with compacta.open(path) as rec:
        rec.pair_contacts(k)
        rec.positions(k if k >= 0 else len(rec) + k)


API = [  # (case id, call(files), exception type, words)
    ("at-rho-nan", lambda f: compacta.open(f["rec"]).at(rho=float("nan")), ValueError, ["rho", "finite"]),
    ("at-rho-five", lambda f: compacta.open(f["rec"]).at(rho=5), ValueError, ["rho = 5", "outside"]),
    ("at-rho-zero", lambda f: compacta.open(f["rec"]).at(rho=0.0), ValueError, ["outside"]),
    ("at-step-nan", lambda f: compacta.open(f["rec"]).at(step=float("nan")), ValueError, ["step", "integer"]),
    ("record-far-negative", lambda f: compacta.open(f["rec"])[-10 ** 4], IndexError, ["record -10000"]),
    ("use-after-close", lambda f: _closed(f["rec"])[0], ValueError, ["closed"]),
    ("open-directory", lambda f: compacta.open(f["dir"]), ValueError, ["adir", "directory"]),
    ("pair-index-negative", lambda f: _open_and_read(f["rec_pair_i_negative"], f["row5_record"]), ValueError,
     ["rec_pair_i_negative", "contacts/pair/i", "-7"]),
    ("pair-index-huge", lambda f: _open_and_read(f["rec_pair_j_huge"], f["row5_record"]), ValueError,
     ["rec_pair_j_huge", "contacts/pair/j", "1000000"]),
    ("pair-start", lambda f: compacta.open(f["rec_bad_start"]), ValueError, ["rec_bad_start", "contacts/pair/start"]),
    ("position-far", lambda f: _open_and_read(f["rec_far_position"], -1), ValueError,
     ["rec_far_position", "position", "outside the die"]),
    ("position-below-punch", lambda f: _open_and_read(f["rec_below_punch"], -1), ValueError,
     ["rec_below_punch", "position", "lower punch"]),
    ("parameter-text", lambda f: compacta.open(f["rec_m_text"]), ValueError, ["rec_m_text", "parameters@m"]),
    ("analyze-eps-tol-negative", lambda f: compacta.analysis.analyze(f["rec"], eps_tol=-1.0), ValueError, ["eps_tol"]),
    ("analyze-cutoff-huge", lambda f: compacta.analysis.analyze(f["rec"], cutoff=1e308), ValueError, ["cutoff"]),
    ("punch-nan", lambda f: compacta.PunchController(strain_increment=float("nan")), ValueError, ["strain_increment"]),
    ("punch-step-nan", lambda f: compacta.PunchController(step=float("nan")), ValueError, ["step"]),
]


def _closed(path):
    rec = compacta.open(path)
    rec.close()
    return rec


@pytest.mark.parametrize("case,call,kind,words", API, ids=[c[0] for c in API])
def test_api_rejects(files, case, call, kind, words):
    import compacta.analysis  # noqa: F401
    import compacta.stats  # noqa: F401
    with pytest.raises(kind) as caught:
        call(files)
    text = str(caught.value)
    assert len(text.splitlines()) == 1, text
    for word in words:
        assert word in text, (word, text)


def test_validation_is_one_layer():
    """The CLI, a campaign table, Scene.die, add_spheres and resume call the same checks (compacta.validation),
    so they refuse the same geometry: here the state check itself, on its own."""
    x = np.array([[0.0, 0.0, 1e-3], [5e-4, 0.0, 1e-3]])
    validation.state(x, np.full(2, 2e-4), 1e-3, "ok", lower=0.0, upper=2e-3)
    with pytest.raises(ValueError, match="outside the die"):
        validation.state(x + [1e-3, 0, 0], np.full(2, 2e-4), 1e-3, "s")
    with pytest.raises(ValueError, match="beyond the upper punch"):
        validation.state(x, np.full(2, 2e-4), 1e-3, "s", upper=5e-4)
    with pytest.raises(ValueError, match="spheres 0 and 1"):
        validation.state(np.array([x[0], x[0]]), np.full(2, 2e-4), 1e-3, "s")


# ---- cases that run ----------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [1, 30])
def test_tiny_legitimate_bed_is_deposited(files, tmp_path, monkeypatch, n):
    """A bed too small for a bulk region is still a bed: written, exit 0, the summary says it has no bulk."""
    out = tmp_path / "tiny.h5"
    code, text, err = run_cli(["deposit", "--n", str(n), "--diameter", "3mm", "--radius", "220um", "--no-cache",
                               "--out", str(out)])
    assert code == 0, err
    assert "bulk none" in text and out.exists()
    assert presets.bed_file_load(out).n == n


def test_large_overlap_warns_at_any_density(files, tmp_path, monkeypatch):
    """One sphere squeezed between the punches reaches gamma/R > 1 at rho = 0.05: the run warns."""
    monkeypatch.setenv("COMPACTA_CACHE", str(tmp_path / "beds"))
    code, _, err = run_cli(["compact", "--quiet", "--n", "1", "--diameter", "3e-3", "--radius", "220e-6",
                            "--rho-max", "0.05", "--out", str(tmp_path / "one.h5")])
    assert code == 0, err
    line = err.strip().splitlines()[-1]
    assert line.startswith("warning: the largest overlap reached gamma/R") and "contact laws" in line
    with compacta.open(tmp_path / "one.h5") as rec:
        assert rec.observable("max_overlap_ratio").max() > validation.OVERLAP_MODEL_LIMIT


def test_ordinary_run_does_not_warn(files, tmp_path):
    code, _, err = run_cli(["compact", "--quiet", "--bed", files["bed"], "--rho-max", "0.6",
                            "--jamming-increment", "0", "--strain-increment", "2e-2", "--out", str(tmp_path / "o.h5")])
    assert code == 0 and "warning" not in err, err


def _viewer_server_module():
    """compacta.viewer.server; skips the test when the viewer bundle is not built."""
    from compacta.viewer import server
    if server.bundle_path() is None:
        pytest.skip("the viewer bundle is not built")
    return server


def _viewer(path):
    return _viewer_server_module().ViewerServer(path, port=0).start()


def _get(url, host=None):
    request = urllib.request.Request(url, headers={"Host": host} if host else {})
    try:
        with urllib.request.urlopen(request, timeout=20) as answer:
            return answer.status, answer.read()
    except urllib.error.HTTPError as err:
        return err.code, err.read()


def test_viewer_refuses_foreign_host_names(files):
    """DNS rebinding: a request whose Host is another site's name is refused; this machine's names are served."""
    viewer = _viewer(files["rec"])
    try:
        url = viewer.url + "api/summary"
        status, body = _get(url, "attacker.example")
        assert status == 403 and b"attacker.example" in body
        port = viewer.httpd.server_address[1]
        for host in (f"localhost:{port}", f"127.0.0.1:{port}", f"[::1]:{port}"):
            assert _get(url, host)[0] == 200, host
        from compacta.viewer.server import SOCKET_TIMEOUT
        assert viewer.httpd.RequestHandlerClass.timeout == SOCKET_TIMEOUT
    finally:
        viewer.stop()


def test_viewer_names_the_record_asked_for_and_survives_a_damaged_one(files):
    viewer = _viewer(files["rec_nan_record"])
    try:
        status, body = _get(viewer.url + "api/state?record=-355")
        assert status == 404 and b"record -355 out of range" in body
        status, body = _get(viewer.url + "api/summary")
        assert status == 200 and json.loads(body)["damaged_records"] == [2]
        status, body = _get(viewer.url + "api/state?record=2")
        assert status == 422 and b"rec_nan_record" in body
        assert _get(viewer.url + "api/state?record=3")[0] == 200
    finally:
        viewer.stop()


def test_view_host_that_cannot_be_listened_on(files):
    _viewer_server_module()
    code, _, err = run_cli(["view", files["rec"], "--port", "0", "--host", "256.1.1.1"])
    check_failure(code, err, ["--host 256.1.1.1", "cannot listen"], files, {}, [])


def test_flipped_bit_in_a_record_fails_its_checksum(files, tmp_path):
    """A raw bit flip in a record's positions (no HDF5 call to recompute the checksum) fails the Fletcher-32
    check of that record's chunk; the other records read as before."""
    path = tmp_path / "flipped.h5"
    shutil.copy(files["rec"], path)
    with h5py.File(path, "r", locking=False) as f:
        d = f["particles/all/position/value"]
        assert d.fletcher32
        chunk = d.id.get_chunk_info(2)
        assert chunk.chunk_offset[0] == 2  # one record per chunk
    blob = bytearray(path.read_bytes())
    blob[chunk.byte_offset + chunk.size // 2] ^= 0x10
    path.write_bytes(bytes(blob))
    with compacta.open(path) as rec, compacta.open(files["rec"]) as clean:
        with pytest.raises(ValueError, match=r"flipped.h5: record 2 of /particles/all/position.*Fletcher32"):
            rec.positions(2)
        assert np.array_equal(rec.positions(3), clean.positions(3))


def test_cg_linear_solver_warns_that_it_is_for_experiments(files, tmp_path):
    """The warning comes before the run; an iteration budget of 1 ends the run at once."""
    code, _, err = run_cli(["compact", "--quiet", "--bed", files["bed"], "--relaxation", "newton",
                            "--linear-solver", "cg", "--max-iterations", "1", "--out", str(tmp_path / "cg.h5")])
    assert err.splitlines()[0].startswith("warning: --linear-solver cg is for experiments"), err
    assert code == 1 and "Traceback" not in err
