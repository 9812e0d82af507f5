"""Bad input, table-driven: the CLI (compact, analyze, deposit, run), the Python API, scene scripts, bed files
and recordings (foreign, truncated, bit-flipped, NaN/inf), each case checked for a non-zero exit (or the right
exception), one line naming the parameter or the file, no traceback, no input overwritten and no result
written. Then the recording under stress: a reader polling a live run, SIGKILL at random times, and the
scale invariance of the solvers (kappa, E from 1e-30 to 1e30).

Most CLI cases call compacta.cli.main in-process (they fail before any work); only signals need a process."""
from __future__ import annotations

import contextlib
import hashlib
import io
import os
import shutil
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

from compacta import cli, packing, presets  # noqa: E402
from compacta.bed import Bed  # noqa: E402
from compacta.compaction import CompactionSettings, build_scene, run_compaction  # noqa: E402

R = 220e-6
D = 12 * R
N = 80
RHO = 0.62


# ---- shared files ----------------------------------------------------------------------------------

def bed_and_recording(root) -> dict:
    """In folder root: a folder adir, a bed file bed.h5, a short recording rec.h5 of it and a text file
    notes.txt; their paths by name (and root's as "tmp")."""
    bed = packing.deposit(N, D, R, seed=2)
    paths = {"tmp": str(root), "dir": str(root / "adir")}
    os.mkdir(paths["dir"])
    paths["bed"] = str(root / "bed.h5")
    presets.bed_file_save(bed, paths["bed"])
    paths["rec"] = str(root / "rec.h5")
    scene = build_scene(bed, compacta.StorakersPlastic(kappa=245e9, m=5), CompactionSettings(strain_increment=2e-2, jamming_increment=0.0, rho_max=RHO),
                        out=paths["rec"])
    run_compaction(scene, echo=None)
    scene["recorder"].close()
    paths["text"] = str(root / "notes.txt")
    with open(paths["text"], "w") as f:
        f.write("not hdf5\n")
    return paths


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A bed file, a short recording of it, and damaged, foreign and NaN-holding variants of both."""
    root = tmp_path_factory.mktemp("bad_input")
    paths = bed_and_recording(root)
    paths["empty"] = str(root / "empty.h5")
    open(paths["empty"], "w").close()
    paths["foreign"] = str(root / "foreign.h5")
    with h5py.File(paths["foreign"], "w") as f:
        f["data"] = np.arange(10.0)
    paths["script_ok"] = str(root / "noop.py")
    with open(paths["script_ok"], "w") as f:
        f.write("pass\n")

    def variant(name, source, edit):
        path = str(root / name)
        shutil.copy(paths[source], path)
        with h5py.File(path, "r+") as f:
            edit(f)
        paths[name] = path

    # Recordings that lie or hold non-finite numbers.
    records = int(h5py.File(paths["rec"], "r")["compacta"].attrs["records"])
    paths["records"] = records

    def set_records(value):
        return lambda f: f["compacta"].attrs.modify("records", value)

    variant("rec_records_high", "rec", set_records(np.int64(records + 5)))
    variant("rec_records_negative", "rec", set_records(np.int64(-5)))
    variant("rec_records_text", "rec", lambda f: f["compacta"].attrs.__setitem__("records", "many"))
    variant("rec_zero", "rec", set_records(np.int64(0)))
    variant("rec_version", "rec", lambda f: f["compacta"].attrs.modify("format_version", np.int64(2)))
    variant("rec_format", "rec", lambda f: f["compacta"].attrs.__setitem__("format", "something-else"))
    variant("rec_no_parameters", "rec", lambda f: f.__delitem__("parameters"))
    variant("rec_no_radius", "rec", lambda f: f.__delitem__("particles/all/radius"))

    def poke(dataset, index, value):
        def edit(f):
            d = f[dataset]
            data = d[()]
            data[index] = value
            d[...] = data
        return edit

    last = records - 1
    for tag, value in (("nan", np.nan), ("inf", np.inf)):
        variant(f"rec_{tag}_sigma", "rec", poke("observables/sigma_upper/value", last, value))
        variant(f"rec_{tag}_density", "rec", poke("observables/density/value", 0, value))
        variant(f"rec_{tag}_position", "rec", poke("particles/all/position/value", (last, 3, 1), value))
        variant(f"rec_{tag}_force", "rec", poke("contacts/pair/force", -1, value))
        variant(f"rec_{tag}_normal", "rec", poke("contacts/pair/normal", (0, 2), value))
        variant(f"rec_{tag}_wall_delta", "rec", poke("contacts/wall/delta", 0, value))
        variant(f"rec_{tag}_radius", "rec", poke("particles/all/radius", 4, value))
        variant(f"rec_{tag}_die_radius", "rec", lambda f, v=value: f["parameters"].attrs.modify("die_radius", v))
        variant(f"rec_{tag}_kappa", "rec", lambda f, v=value: f["parameters"].attrs.modify("kappa", v))
    variant("rec_count_beyond", "rec", poke("contacts/pair/count", last, 10**9))
    variant("rec_start_negative", "rec", poke("contacts/pair/start", last, -7))

    # Beds.
    def bed_variant(name, positions=None, **meta):
        path = str(root / name)
        shutil.copy(paths["bed"], path)
        with h5py.File(path, "r+") as f:
            if positions is not None:
                x = f["positions"][()]
                positions(x)
                f["positions"][...] = x
            for key, value in meta.items():
                f["compacta"].attrs[key] = value
        paths[name] = path

    x0 = presets.bed_file_load(paths["bed"]).positions

    def coincident(x):
        x[1] = x[0]

    def outside(x):
        x[3] = (10e-3, 0.0, x[3, 2])

    def below(x):
        x[5, 2] = -5 * R

    bed_variant("bed_coincident", coincident)
    bed_variant("bed_outside", outside)
    bed_variant("bed_below", below)
    bed_variant("bed_nan", lambda x: x.__setitem__((2, 0), np.nan))
    bed_variant("bed_inf", lambda x: x.__setitem__((7, 2), np.inf))
    bed_variant("bed_radius_nan", radius=np.nan)
    bed_variant("bed_radius_negative", radius=-R)
    bed_variant("bed_die_small", die_diameter=R)
    bed_variant("bed_version", format_version=7)
    bed_variant("bed_format", format="compacta-recording")
    bed_variant("bed_n_wrong", n=N + 3)
    assert np.array_equal(x0, presets.bed_file_load(paths["bed"]).positions)

    # Truncated and bit-flipped copies of both kinds of file.
    for source in ("rec", "bed"):
        blob = open(paths[source], "rb").read()
        for fraction in (0.0, 0.05, 0.3, 0.6, 0.9, 0.999):
            name = f"{source}_cut{round(fraction * 1000)}"
            with open(root / name, "wb") as f:
                f.write(blob[: int(len(blob) * fraction)])
            paths[name] = str(root / name)
        for k, offset in enumerate(flip_offsets(blob)):
            name = f"{source}_flip{k}"
            damaged = bytearray(blob)
            damaged[offset] ^= 0x5A
            with open(root / name, "wb") as f:
                f.write(bytes(damaged))
            paths[name] = str(root / name)
    return paths


def flip_offsets(blob: bytes) -> list[int]:
    """Bytes whose corruption a checksum must catch: in the superblock and in object headers (the latest HDF5
    format, which the recorder and the bed writer use, checksums all of its metadata)."""
    offsets = [9, 12, 20, 30, 44]  # superblock version 3 (48 bytes, checksummed)
    headers, start = [], blob.find(b"OHDR")
    while start >= 0:
        headers.append(start + 6)
        start = blob.find(b"OHDR", start + 4)
    picks = np.linspace(0, len(headers) - 1, 7).round().astype(int)  # 7 object headers spread over the file
    return offsets + [headers[k] for k in picks]


def digest(path) -> str | None:
    if not os.path.isfile(path):
        return None
    return hashlib.sha1(open(path, "rb").read()).hexdigest()


# ---- running a case --------------------------------------------------------------------------------

def run_cli(argv, env=None) -> tuple[int, str, str]:
    """compacta.cli.main(argv) in this process: (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    saved = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    old_argv = sys.argv[:]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = cli.main(argv)
            except SystemExit as stop:  # argparse
                code = stop.code if isinstance(stop.code, int) else 1
    finally:
        for s, h in saved.items():
            signal.signal(s, h)
        sys.argv = old_argv
    return code, out.getvalue(), err.getvalue()


def error_line(stderr: str) -> str:
    """The message a case must give: stderr's last line (argparse prints its usage before it)."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    return lines[-1] if lines else ""


def check_failure(code, stderr, expect, files, before, outputs):
    assert code != 0, f"exit 0; stderr: {stderr!r}"
    assert "Traceback" not in stderr, stderr
    line = error_line(stderr)
    assert "error" in line or "interrupted" in line, stderr
    usage_free = [s for s in stderr.splitlines() if s.strip() and not s.startswith(("usage:", " "))]
    assert len(usage_free) <= 2, f"more than one message line: {stderr!r}"  # a warning may precede the error
    for word in expect:
        assert word.lower() in line.lower(), f"{word!r} not in {line!r}"
    for name, value in before.items():
        assert digest(files[name]) == value, f"{name} was modified"
    for path in outputs:
        if os.path.exists(path):  # a run that failed later keeps only complete, converged records
            with compacta.open(path) as rec:
                assert np.all(rec.observable("converged") == 1.0) if len(rec) else True


SHARED = ("bed", "rec")

# (case id, argv, words the error line must contain). {name} is a path from the files fixture; compact
# cases get --out {tmp}/<id>.h5 unless they give one, and that file must not appear.
COMPACT = [
    ("n-zero", "--n 0", ["n"]),
    ("n-negative", "--n -5", ["n"]),
    ("n-float", "--n 1e9", ["--n"]),
    ("n-text", "--n many", ["--n"]),
    ("n-huge", "--n 1000000000", ["GB"]),
    ("diameter-zero", "--diameter 0", ["die_diameter"]),
    ("diameter-negative", "--diameter -1e-3", ["die_diameter"]),
    ("diameter-nan", "--diameter nan", ["die_diameter"]),
    ("diameter-inf", "--diameter inf", ["die_diameter"]),
    ("diameter-huge", "--diameter 1e3", ["GB"]),
    ("diameter-below-2R", "--diameter 3e-4", ["radius"]),
    ("radius-zero", "--radius 0", ["radius"]),
    ("radius-negative", "--radius -1", ["radius"]),
    ("radius-nan", "--radius nan", ["radius"]),
    ("radius-tiny", "--radius 1e-12", ["GB"]),
    ("seed-negative", "--seed -1", ["seed"]),
    ("m-below-1", "--bed {bed} --m 0.5", ["--m"]),
    ("m-nan", "--bed {bed} --m nan", ["--m"]),
    ("m-inf", "--bed {bed} --m inf", ["--m"]),
    ("kappa-zero", "--bed {bed} --kappa 0", ["--kappa"]),
    ("kappa-negative", "--bed {bed} --kappa -1", ["--kappa"]),
    ("kappa-nan", "--bed {bed} --kappa nan", ["--kappa"]),
    ("kappa-inf", "--bed {bed} --kappa inf", ["--kappa"]),
    ("kappa-1e-300", "--bed {bed} --kappa 1e-300", ["--kappa", "double precision"]),
    ("kappa-1e300", "--bed {bed} --kappa 1e300", ["--kappa", "double precision"]),
    ("E-zero", "--bed {bed} --law hertz --E 0", ["--E"]),
    ("E-nan", "--bed {bed} --law hertz --E nan", ["--E"]),
    ("E-1e-300", "--bed {bed} --law hertz --E 1e-300", ["--E"]),
    ("nu-half", "--bed {bed} --law hertz --nu 0.5", ["--nu"]),
    ("nu-minus-one", "--bed {bed} --law hertz --nu -1", ["--nu"]),
    ("nu-nan", "--bed {bed} --law hertz --nu nan", ["--nu"]),
    ("law-unknown", "--law glue", ["--law"]),
    ("relaxation-unknown", "--relaxation magic", ["--relaxation"]),
    ("neighbours-unknown", "--neighbours all", ["--neighbours"]),
    ("linear-solver-unknown", "--linear-solver lu", ["--linear-solver"]),
    ("preset-unknown", "--preset 7k", ["--preset"]),
    ("rho-zero", "--bed {bed} --rho-max 0", ["--rho-max"]),
    ("rho-negative", "--bed {bed} --rho-max -0.5", ["--rho-max"]),
    ("rho-nan", "--bed {bed} --rho-max nan", ["--rho-max"]),
    ("rho-inf", "--bed {bed} --rho-max inf", ["--rho-max"]),
    ("rho-two", "--bed {bed} --rho-max 2", ["--rho-max"]),
    ("rho-below-rho0", "--bed {bed} --rho-max 0.3", ["--rho-max", "rho0"]),
    ("increment-zero", "--bed {bed} --strain-increment 0", ["--strain-increment"]),
    ("increment-negative", "--bed {bed} --strain-increment -0.01", ["--strain-increment"]),
    ("increment-half", "--bed {bed} --strain-increment 0.5", ["--strain-increment"]),
    ("increment-nan", "--bed {bed} --strain-increment nan", ["--strain-increment"]),
    ("increment-1e-300", "--bed {bed} --strain-increment 1e-300", ["--strain-increment"]),
    ("increment-2e-7", "--bed {bed} --strain-increment 2e-7 --rho-max 0.9", ["--strain-increment", "steps"]),
    ("jamming-increment-negative", "--bed {bed} --jamming-increment -1e-3", ["--jamming-increment"]),
    ("jamming-increment-half", "--bed {bed} --jamming-increment 0.5", ["--jamming-increment"]),
    ("jamming-increment-nan", "--bed {bed} --jamming-increment nan", ["--jamming-increment"]),
    ("jamming-increment-2e-7", "--bed {bed} --jamming-increment 2e-7 --rho-max 0.9", ["--jamming-increment", "steps"]),
    ("jamming-span-negative", "--bed {bed} --jamming-span -0.01", ["--jamming-span"]),
    ("jamming-from-negative", "--bed {bed} --jamming-from -0.5", ["--jamming-from"]),
    ("tol-zero", "--bed {bed} --tol 0", ["--tol"]),
    ("tol-negative", "--bed {bed} --tol -1e-9", ["--tol"]),
    ("tol-nan", "--bed {bed} --tol nan", ["--tol"]),
    ("tol-one", "--bed {bed} --tol 1", ["--tol"]),
    ("max-iterations-zero", "--bed {bed} --max-iterations 0", ["--max-iterations"]),
    ("max-iterations-negative", "--bed {bed} --max-iterations -3", ["--max-iterations"]),
    ("bed-missing", "--bed {tmp}/nowhere.h5", ["nowhere.h5"]),
    ("bed-directory", "--bed {dir}", ["adir", "directory"]),
    ("bed-text", "--bed {text}", ["notes.txt"]),
    ("bed-empty-file", "--bed {empty}", ["empty.h5"]),
    ("bed-foreign", "--bed {foreign}", ["foreign.h5", "not a compacta bed"]),
    ("bed-is-recording", "--bed {rec}", ["rec.h5", "not a compacta bed"]),
    ("bed-coincident", "--bed {bed_coincident}", ["bed_coincident", "spheres 0 and 1"]),
    ("bed-outside-die", "--bed {bed_outside}", ["bed_outside", "outside the die"]),
    ("bed-below-floor", "--bed {bed_below}", ["bed_below", "below the lower punch"]),
    ("bed-nan", "--bed {bed_nan}", ["bed_nan", "NaN"]),
    ("bed-inf", "--bed {bed_inf}", ["bed_inf", "infinity"]),
    ("bed-radius-nan", "--bed {bed_radius_nan}", ["bed_radius_nan", "radius"]),
    ("bed-radius-negative", "--bed {bed_radius_negative}", ["bed_radius_negative", "radius"]),
    ("bed-die-small", "--bed {bed_die_small}", ["bed_die_small", "die diameter"]),
    ("bed-version", "--bed {bed_version}", ["bed_version", "version"]),
    ("bed-format", "--bed {bed_format}", ["bed_format", "not a compacta bed"]),
    ("bed-n-wrong", "--bed {bed_n_wrong}", ["bed_n_wrong", "n ="]),
    ("bed-and-preset", "--bed {bed} --preset 6k", ["--bed", "--preset"]),
    ("out-is-bed", "--bed {bed} --out {bed}", ["--out", "input"]),
    ("out-is-directory", "--bed {bed} --out {dir}", ["--out", "directory"]),
    ("out-missing-folder", "--bed {bed} --out {tmp}/no/such/out.h5", ["--out", "does not exist"]),
    ("out-proc", "--bed {bed} --out /proc/compacta-out.h5", ["--out", "/proc"]),
    ("out-dev-full", "--bed {bed} --out /dev/full", ["--out", "not a regular file"]),
    ("out-empty", "--bed {bed} --out=", ["--out"]),
]
for fraction in (0.0, 0.05, 0.3, 0.6, 0.9, 0.999):
    COMPACT.append((f"bed-truncated-{fraction}", f"--bed {{bed_cut{round(fraction * 1000)}}}",
                    [f"bed_cut{round(fraction * 1000)}"]))
for k in range(12):
    COMPACT.append((f"bed-flipped-{k}", f"--bed {{bed_flip{k}}}", [f"bed_flip{k}"]))

RECORDING_DAMAGE = [
    ("missing", "{tmp}/nothing.h5", ["nothing.h5"]),
    ("directory", "{dir}", ["adir"]),
    ("text", "{text}", ["notes.txt", "not an HDF5 file"]),
    ("empty-file", "{empty}", ["empty.h5"]),
    ("foreign", "{foreign}", ["foreign.h5", "not a compacta recording"]),
    ("bed-file", "{bed}", ["bed.h5", "not a compacta recording"]),
    ("records-beyond-data", "{rec_records_high}", ["rec_records_high", "records"]),
    ("records-negative", "{rec_records_negative}", ["rec_records_negative", "negative"]),
    ("records-text", "{rec_records_text}", ["rec_records_text", "records"]),
    ("zero-records", "{rec_zero}", ["rec_zero", "no complete records"]),
    ("version", "{rec_version}", ["rec_version", "version"]),
    ("format", "{rec_format}", ["rec_format", "not a compacta recording"]),
    ("no-parameters", "{rec_no_parameters}", ["rec_no_parameters", "parameters"]),
    ("no-radius", "{rec_no_radius}", ["rec_no_radius", "radius"]),
    ("contact-count-beyond", "{rec_count_beyond}", ["rec_count_beyond", "contacts/pair"]),
    ("contact-start-negative", "{rec_start_negative}", ["rec_start_negative", "contacts/pair"]),
]
for tag in ("nan", "inf"):
    for what, word in (("sigma", "sigma_upper"), ("density", "density"), ("position", "position"),
                       ("force", "force"), ("normal", "normal"), ("wall_delta", "delta"), ("radius", "radius"),
                       ("die_radius", "die_radius"), ("kappa", "kappa")):
        RECORDING_DAMAGE.append((f"{tag}-{what}", f"{{rec_{tag}_{what}}}", [f"rec_{tag}_{what}", word]))
for fraction in (0.0, 0.05, 0.3, 0.6, 0.9, 0.999):
    RECORDING_DAMAGE.append((f"truncated-{fraction}", f"{{rec_cut{round(fraction * 1000)}}}",
                             [f"rec_cut{round(fraction * 1000)}"]))
for k in range(12):
    RECORDING_DAMAGE.append((f"flipped-{k}", f"{{rec_flip{k}}}", [f"rec_flip{k}"]))

ANALYZE = [
    ("eps-tol-negative", "{rec} --eps-tol -1", ["--eps-tol"]),
    ("eps-tol-nan", "{rec} --eps-tol nan", ["--eps-tol"]),
    ("eps-tol-inf", "{rec} --eps-tol inf", ["--eps-tol"]),
    ("eps-tol-ten", "{rec} --eps-tol 10", ["--eps-tol"]),
    ("gap-negative", "{rec} --gap -1", ["--gap"]),
    ("gap-nan", "{rec} --gap nan", ["--gap"]),
    ("gap-huge", "{rec} --gap 1e6", ["--gap"]),
    ("bins-zero", "{rec} --bins 0", ["--bins"]),
    ("bins-one", "{rec} --bins 1", ["--bins"]),
    ("bins-negative", "{rec} --bins -4", ["--bins"]),
    ("state-figures-negative", "{rec} --state-figures -1", ["--state-figures"]),
    ("states-comma", "{rec} --states ,", ["--states"]),
    ("states-text", "{rec} --states some", ["--states"]),
    ("states-out-of-range", "{rec} --states 999", ["999"]),
    ("rho-c-unknown", "{rec} --rho-c fixed", ["--rho-c"]),
    ("pressure-unknown", "{rec} --pressure side", ["--pressure"]),
    ("json-directory", "{rec} --json {dir}", ["--json", "directory"]),
    ("json-is-recording", "{rec} --json {rec}", ["--json", "input"]),
    ("json-missing-folder", "{rec} --json {tmp}/no/out.json", ["--json", "does not exist"]),
    ("plots-is-file", "{rec} --plots {text}", ["--plots", "not a folder"]),
    ("plots-missing-parent", "{rec} --plots {tmp}/no/such/figures", ["--plots", "does not exist"]),
] + [(f"recording-{name}", path, words) for name, path, words in RECORDING_DAMAGE]

DEPOSIT = [
    ("nothing", "", ["--preset"]),
    ("preset-and-n", "--preset 6k --n 10", ["--preset"]),
    ("partial", "--n 10 --diameter 3mm", ["--radius"]),
    ("n-zero", "--n 0 --diameter 3mm --radius 220um", ["n"]),
    ("diameter-negative", "--n 10 --diameter -3mm --radius 220um", ["die_diameter"]),
    ("radius-unit", "--n 10 --diameter 3mm --radius 220parsec", ["--radius"]),
    ("radius-too-big", "--n 10 --diameter 3mm --radius 2mm", ["radius"]),
    ("out-directory", "--n 10 --diameter 3mm --radius 220um --out {dir}", ["--out", "directory"]),
    ("out-is-input-folder", "--n 10 --diameter 3mm --radius 220um --out {tmp}/no/bed.h5", ["--out", "does not exist"]),
    ("diameter-huge", "--n 10 --diameter 1000m --radius 220um", ["GB"]),
    ("n-huge", "--n 1000000000 --diameter 3mm --radius 220um", ["GB"]),
]

RUN = [
    ("missing", "{tmp}/none.py", ["none.py"]),
    ("directory", "{dir}", ["adir", "directory"]),
]

SCRIPTS = {  # scene scripts that misuse the API: one line naming the script's line and the problem
    "punch-strain": ("compacta.PunchController(strain_increment=0.7)", ["strain_increment"]),
    "punch-step-and-strain": ("compacta.PunchController(step=1e-6, strain_increment=1e-3)", ["strain_increment"]),
    "density-negative": ("compacta.density(-1)", ["density"]),
    "density-nan": ("compacta.density(float('nan'))", ["density"]),
    "pressure-zero": ("compacta.pressure(0)", ["pressure"]),
    "recorder-no-fields": ("compacta.Hdf5Recorder('x.h5', fields=[])", ["fields"]),
    "recorder-unknown-field": ("compacta.Hdf5Recorder('x.h5', fields=['velocity'])", ["velocity"]),
    "recorder-every-zero": ("compacta.Hdf5Recorder('x.h5', every=0)", ["every"]),
    "recorder-directory": ("compacta.Hdf5Recorder('.')", ["directory"]),
    "fire-tol": ("compacta.FireRelaxation(tol=-1)", ["tol"]),
    "lbfgs-memory": ("compacta.LbfgsRelaxation(memory=0)", ["memory"]),
    "newton-solver": ("compacta.NewtonRelaxation(linear_solver='lu')", ["linear_solver"]),
    "scene-die-no-bed": ("compacta.Scene.die('bed', LAW)", ["Bed"]),
    "scene-die-bad-law": ("compacta.Scene.die(BED, 'hard')", ["law"]),
    "scene-die-punch-below-bed": ("X = compacta.Scene.die(BED, LAW, upper_punch_z=1e-4); X.engines = "
                                  "[compacta.PunchController(strain_increment=1e-2, until=compacta.density(0.5))]; X.run(1)",
                                  ["upper_punch_z"]),
    "positions-below-floor": ("S.positions = BED.positions - [0, 0, 1e-2]; S.run(1)", ["lower punch"]),
    "scene-die-punch-nan": ("compacta.Scene.die(BED, LAW, upper_punch_z=float('nan'))", ["upper_punch_z"]),
    "no-engines": ("compacta.Scene.die(BED, LAW).run(5)", ["engines"]),
    "engines-not-engines": ("setattr(compacta.Scene.die(BED, LAW), 'engines', [1])", ["engines"]),
    "run-negative": ("S.run(-1)", ["steps"]),
    "engines-reused": ("S.run(1); T = compacta.Scene.die(BED, LAW); T.engines = S.engines; T.run(1)",
                       ["another scene"]),
    "two-recorders": ("A = compacta.Hdf5Recorder('same.h5'); compacta.Hdf5Recorder('same.h5')", ["same.h5"]),
    "punch-without-target": ("S2 = compacta.Scene.die(BED, LAW); S2.engines = [compacta.PunchController(strain_increment=0.3, jamming_increment=0),"
                             " compacta.NeighbourCollider(), compacta.LbfgsRelaxation()]; S2.run(200)",
                             ["density reached 1"]),
    "bed-nan": ("compacta.Bed(np.full((2, 3), np.nan), 1e-4, 1e-3)", ["NaN"]),
    "bed-radius": ("compacta.Bed(np.zeros((1, 3)), -1.0, 1e-3)", ["radius"]),
    "deposit-tiny-radius": ("packing.deposit(10, 3e-3, 1e-12)", ["GB"]),
    "deposit-huge-die": ("packing.deposit(10, 1e3, 220e-6)", ["GB"]),
    "label-type": ("compacta.PunchController(strain_increment=1e-2, label=3)", ["label"]),
    "unknown-engine-label": ("S['nothing']", ["nothing"]),
}
SCRIPT_HEAD = textwrap.dedent("""
    import numpy as np
    import compacta
    from compacta import packing
    BED = packing.deposit(40, 10 * 220e-6, 220e-6, seed=1)
    LAW = compacta.StorakersPlastic(kappa=245e9, m=5)
    S = compacta.Scene.die(BED, LAW)
    S.engines = [compacta.PunchController(strain_increment=1e-2, until=compacta.density(0.5), label="punch"),
                 compacta.NeighbourCollider(), compacta.LbfgsRelaxation()]
""")


def _case_paths(files, text):
    """The case's arguments with its paths filled in; a negative value is joined to its option (--x=-1), which
    argparse would otherwise take for an option."""
    import re
    return re.sub(r"(--[\w-]+) (-[^-\s]\S*)", r"\1=\2", text.format(**files))


@pytest.mark.parametrize("case,args,expect", COMPACT, ids=[c[0] for c in COMPACT])
def test_compact_rejects(files, monkeypatch, case, args, expect):
    monkeypatch.setenv("COMPACTA_CACHE", os.path.join(files["tmp"], "cache"))
    argv = ["compact", "--quiet", *_case_paths(files, args).split()]
    outputs = []
    if not any(a.startswith("--out") for a in argv):
        outputs = [os.path.join(files["tmp"], f"{case}.h5")]
        argv += ["--out", outputs[0]]
    before = {name: digest(files[name]) for name in SHARED}
    code, _, err = run_cli(argv)
    check_failure(code, err, expect, files, before, [])
    for path in outputs:
        assert not os.path.exists(path), f"{path} was written"


@pytest.mark.parametrize("case,args,expect", ANALYZE, ids=[c[0] for c in ANALYZE])
def test_analyze_rejects(files, case, args, expect):
    json_out = os.path.join(files["tmp"], f"{case}.json")
    argv = ["analyze", *_case_paths(files, args).split()]
    if "--json" not in argv:
        argv += ["--json", json_out]
    before = {name: digest(files[name]) for name in SHARED}
    code, _, err = run_cli(argv)
    check_failure(code, err, expect, files, before, [])
    assert not os.path.exists(json_out), "a JSON result was written"


@pytest.mark.parametrize("case,args,expect", DEPOSIT, ids=[c[0] for c in DEPOSIT])
def test_deposit_rejects(files, monkeypatch, case, args, expect):
    monkeypatch.setenv("COMPACTA_CACHE", os.path.join(files["tmp"], "cache"))
    code, _, err = run_cli(["deposit", *_case_paths(files, args).split()])
    check_failure(code, err, expect, files, {}, [])


@pytest.mark.parametrize("case,args,expect", RUN, ids=[c[0] for c in RUN])
def test_run_rejects(files, case, args, expect):
    code, _, err = run_cli(["run", *_case_paths(files, args).split()])
    check_failure(code, err, expect, files, {}, [])


@pytest.mark.parametrize("case", sorted(SCRIPTS))
def test_scene_script_errors_are_one_line(files, tmp_path, monkeypatch, case):
    body, expect = SCRIPTS[case]
    script = tmp_path / f"{case}.py"
    script.write_text(SCRIPT_HEAD + body + "\n")
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(["run", str(script)])
    check_failure(code, err, expect + [f"{case}.py:"], files, {}, [])


def test_recording_errors_name_the_file(files):
    """The Python API gives RecordingError (a ValueError) for every damaged recording, never another type."""
    for name, path, words in RECORDING_DAMAGE:
        path = path.format(**files)
        with pytest.raises(ValueError) as caught:
            with compacta.open(path) as rec:
                if len(rec) == 0:
                    raise compacta.RecordingError(f"{path}: no complete records")
                for k in range(len(rec)):
                    rec.positions(k), rec.pair_contacts(k), rec.wall_contacts(k)
        assert os.path.basename(path) in str(caught.value) or name == "missing", (name, caught.value)


# ---- cases that run: a failed solve, warnings --------------------------------------------------------

def test_convergence_error_is_one_line(files, tmp_path):
    out = str(tmp_path / "fail.h5")
    code, _, err = run_cli(["compact", "--quiet", "--bed", files["bed"], "--max-iterations", "1",
                            "--relaxation", "fire", "--out", out])
    assert code == 1 and "Traceback" not in err
    line = error_line(err)
    assert "step" in line and "residual" in line and "did not converge" in line, err
    with compacta.open(out) as rec:  # created before the first step; no unconverged record in it
        assert np.all(rec.observable("converged") == 1.0)


@pytest.mark.parametrize("rho", ["0.99", "1", "1.5"])
def test_density_beyond_the_model_warns(files, tmp_path, rho):
    """The warning comes first; the run itself is cut short by an iteration budget to keep the test fast."""
    code, _, err = run_cli(["compact", "--quiet", "--bed", files["bed"], "--rho-max", rho, "--max-iterations", "1",
                            "--out", str(tmp_path / "w.h5")])
    assert err.splitlines()[0].startswith("warning: --rho-max"), err
    assert "contact laws" in err.splitlines()[0]


def test_single_sphere_overlap_ratio_counts_walls(tmp_path):
    """One sphere squeezed between the punches: its largest overlap is with the walls."""
    bed = Bed(np.array([[0.0, 0.0, R]]), R, 4 * R)
    scene = compacta.Scene.die(bed, compacta.StorakersPlastic(kappa=245e9, m=5))
    scene.engines = [compacta.PunchController(strain_increment=0.2, until=compacta.density(0.3), label="punch"),
                     compacta.NeighbourCollider(), compacta.LbfgsRelaxation(label="relax")]
    scene.run_until(lambda s: s["punch"].done, max_steps=50)
    gap = scene.measure()["punch_gap"]
    assert gap < 2 * R
    assert scene.relaxation["max_overlap_ratio"] == pytest.approx((2 * R - gap) / R, rel=1e-6)


# ---- signals -----------------------------------------------------------------------------------------

@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_signals_end_a_run_with_one_line(files, tmp_path, signum, launcher):
    out = tmp_path / "sig.h5"
    proc = subprocess.Popen([launcher, "compact", "--bed", files["bed"], "--rho-max", "0.9", "--strain-increment",
                             "1e-3", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in proc.stdout:  # the curve header: the run has started
        if line.startswith(" step"):
            break
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert signal.Signals(signum).name in err and "keeps every completed step" in err


def test_interrupted_analysis_claims_no_recording(files, launcher):
    """Ctrl-C in `analyze` (or while it starts) is one line that says nothing about a recording's steps."""
    proc = subprocess.Popen([launcher, "analyze", files["rec"]], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the analysis finished before the interrupt")
    assert proc.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "interrupted by SIGINT" in err and "step" not in err


@pytest.mark.parametrize("delay", [0.02, 0.1, 0.2, 0.35])
def test_interrupt_during_imports_is_one_line(tmp_path, delay, launcher):
    proc = subprocess.Popen([launcher, "analyze", "x.h5"], stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode != 0
    assert "Traceback" not in err, err


# ---- live reading, kills, scale invariance ---------------------------------------------------------------

WRITER = textwrap.dedent("""
    import sys
    from compacta import presets
    from compacta.compaction import CompactionSettings, build_scene, law_from, punch_steps, run_compaction
    bed = presets.bed_file_load(sys.argv[1])
    scene = build_scene(bed, law_from("storakers", m=5), CompactionSettings(strain_increment=float(sys.argv[3]), jamming_increment=0.0,
                        rho_max=float(sys.argv[4])), out=sys.argv[2])
    print("ready", flush=True)
    pause = float(sys.argv[5])
    if pause > 0:  # a writer slow enough for a reader to poll it many times, on any machine
        import time
        for _ in punch_steps(scene):
            time.sleep(pause)
    else:
        run_compaction(scene, echo=None)
""")


def _writer(files, tmp_path, out, strain, rho, pause=0.0):
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    return subprocess.Popen([sys.executable, str(script), files["bed"], str(out), str(strain), str(rho), str(pause)],
                            stdout=subprocess.PIPE, text=True)


def _snapshot(path):
    """Every complete record as bytes (positions and the observables), or None while the file is missing."""
    try:
        rec = compacta.open(path)
    except compacta.RecordingError as err:
        if "no such file" in str(err):
            return None
        raise
    with rec:
        observed = [v for name, v in sorted(rec.observables.items()) if not name.endswith("_seconds")]
        return [(rec.positions(k).tobytes(), tuple(float(v[k]) for v in observed),
                 rec.pair_contacts(k)["force"].tobytes(), rec.wall_contacts(k)["force"].tobytes())
                for k in range(len(rec))]


def test_polling_reader_never_sees_an_incomplete_record(files, tmp_path):
    out = tmp_path / "live.h5"
    proc = _writer(files, tmp_path, out, 2e-3, 0.5, pause=0.02)
    seen = {}
    polls = 0
    while proc.poll() is None:
        snap = _snapshot(out)
        if snap is not None:
            polls += 1
            for k, record in enumerate(snap):
                seen.setdefault(k, []).append(record)
        time.sleep(0.01)
    assert proc.returncode == 0
    final = _snapshot(out)
    assert polls >= 5 and len(final) > 10
    for k, reads in seen.items():
        for record in reads:
            assert record == final[k], f"record {k} read live differs from the finished file"
    assert any(len(r) for r in seen.values())


def test_open_for_write_mark_is_read_from_the_superblock(files, tmp_path):
    """A reader that finds a live file "truncated" (its writer extending it) checks HDF5's open-for-write mark."""
    from compacta.recording import _marked_open_for_write
    assert not _marked_open_for_write(files["rec"])  # closed by its recorder
    assert not _marked_open_for_write(files["text"]) and not _marked_open_for_write(tmp_path / "missing.h5")
    out = tmp_path / "live.h5"
    proc = _writer(files, tmp_path, out, 2e-3, 0.5, pause=0.02)
    try:
        while not (out.exists() and _snapshot(out)) and proc.poll() is None:
            time.sleep(0.01)
        assert proc.poll() is None, "the writer finished before its file could be read live"
        assert _marked_open_for_write(out)
    finally:
        proc.kill()
        proc.wait()
    assert _marked_open_for_write(out)  # a killed writer leaves the mark
    assert len(_snapshot(out)) >= 1


@pytest.mark.slow   # kills a run at several random times: about 11 s
def test_sigkill_keeps_every_complete_record(files, tmp_path):
    """20 kills at random times of a run on the small bed, one before the first record among them: every
    complete record reads back bit-identical to the uninterrupted run."""
    reference = tmp_path / "reference.h5"
    proc = _writer(files, tmp_path, reference, 2e-2, 0.58)
    assert proc.stdout.readline().strip() == "ready"
    started = time.perf_counter()
    assert proc.wait() == 0
    duration = time.perf_counter() - started
    full = _snapshot(reference)
    assert len(full) > 5
    rng = np.random.default_rng(7)
    kept = []
    for k in range(20):
        out = tmp_path / f"killed{k}.h5"
        proc = _writer(files, tmp_path, out, 2e-2, 0.58)
        assert proc.stdout.readline().strip() == "ready"  # the scene is built, the file not yet created
        if k == 1:  # as soon as the file exists: it must already be a valid recording (zero records)
            while not out.exists() and proc.poll() is None:
                time.sleep(0.0005)
        else:
            time.sleep(0.0 if k == 0 else rng.uniform(0, duration))
        proc.kill()
        proc.wait()
        snap = _snapshot(out)
        kept.append(-1 if snap is None else len(snap))
        for j, record in enumerate(snap or []):
            assert record == full[j], f"kill {k}: record {j} differs"
    print("records kept by the kills:", kept)
    assert kept[0] <= 0, "the first kill came before the first record"
    assert kept[1] >= 0, "a file killed right after its creation is a valid recording"
    assert len(set(kept)) > 3, f"the kills did not spread over the run: {kept}"


def _compact_scaled(bed, law, scale):
    scene = build_scene(bed, law, CompactionSettings(strain_increment=2e-2, jamming_increment=0.0, rho_max=0.66))
    run_compaction(scene, echo=None)
    m = scene.measure()
    z = 2 * len(scene.pair_contacts()["force"]) / bed.n
    return m["sigma_upper"] / scale, z, scene.positions.copy(), scene.step


@pytest.mark.parametrize("law", ["storakers", "hertz"])
def test_solvers_are_scale_free(files, law):
    bed = presets.bed_file_load(files["bed"])
    results = []
    for scale in (1e-200, 1e-30, 1.0, 1e30, 1e100):
        model = (compacta.StorakersPlastic(kappa=scale, m=5) if law == "storakers"
                 else compacta.HertzElastic(E=scale, nu=0.3))
        results.append(_compact_scaled(bed, model, scale))
    sigma, z, x, steps = results[2]
    assert sigma > 0 and z > 3
    for other in results:
        assert other[3] == steps
        assert other[0] == pytest.approx(sigma, rel=1e-9)
        assert other[1] == z
        np.testing.assert_allclose(other[2], x, rtol=0, atol=1e-9 * R)


def test_soft_law_recording_analyses_like_a_stiff_one(files, tmp_path):
    """kappa = 1e-200 Pa: forces ~1e-208 N, whose squares underflow; the statistics depend on force ratios only."""
    import warnings
    from compacta import analysis
    bed = presets.bed_file_load(files["bed"])
    out = {}
    for kappa in (1e-200, 245e9):
        path = tmp_path / f"k{kappa:g}.h5"
        scene = build_scene(bed, compacta.StorakersPlastic(kappa=kappa, m=5),
                            CompactionSettings(strain_increment=2e-2, jamming_increment=0.0, rho_max=RHO), out=str(path))
        run_compaction(scene, echo=None)
        scene["recorder"].close()
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            out[kappa] = analysis.analyze(str(path), states=[-1]).json["fabric"]["states"][0]
    # This small bed has no bulk at RHO: its contacts are the near-wall region's.
    soft, stiff = out[1e-200]["near_wall"], out[245e9]["near_wall"]
    assert soft["all"]["force"]["n"] == stiff["all"]["force"]["n"] > 0
    for name in ("a20", "a40", "a60"):
        a, b = soft["all"]["force"]["projection"][name], stiff["all"]["force"]["projection"][name]
        assert a["value"] == pytest.approx(b["value"], rel=1e-9, abs=1e-12)
