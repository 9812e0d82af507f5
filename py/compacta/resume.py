"""Continue a compaction that `compacta compact` recorded, from its last complete record: what `compacta resume`
runs. A killed run keeps every record it completed (doc/file-format.md); this takes the last one's positions
and punch heights, puts the punch controller where the uninterrupted run would have had it (its jamming
schedule and retry refinement, replayed from the recorded densities, jammed flags and retries), and appends
the new records to a copy of the recording. With L-BFGS (the default; tests/python/test_resume.py), FIRE or
gradient flow the resumed path is the uninterrupted one bit for bit, because nothing else carries over between
steps: every solve starts from rest with an empty history, and the collider's touching pairs are in (i, j)
order whenever its list was built. Newton carries its Levenberg-Marquardt shift from step to step, which a
resumed Newton run starts afresh: the same equilibrium criterion, possibly another path."""
from __future__ import annotations

import os

import h5py
import numpy as np

from . import laws, parameters, validation, writelock
from .bed import Bed
from .compaction import build_scene
from .settings import ENGINE_SETTINGS, CompactionSettings, setting_declaration
from .recording import Recording, RecordingError, _open_hdf5
from .scene import Scene

# What a resumable recording must hold: the last state's positions, its punch heights and density, and the
# solver's jammed flag and retries of every step (the controller's schedule follows them).
REQUIRED_FIELDS = ("positions", "punch", "solver")
# Recorded by compaction.build_scene since recordings could be resumed; a recording without them was not
# written by `compacta compact`. (Recording.parameters reads an older name, such as tolerance, as today's.)
SETTING_KEYS = ("strain_increment", "jamming_increment", "jamming_span", "jamming_from", "rho_max", "tol",
                "relaxation", "neighbours", "double_ended", "radius", "die_diameter")
# The settings a recording made before they existed lacks, and what its run did instead: it doubled its
# increment after the span whatever came next, and took the solvers' own unjammed threshold. Its path is
# replayed and continued so.
BEFORE_THE_SETTING = {"jamming_ramp": 2.0, "jamming_restart": False, "unjammed_fraction": 0.0}
# Per-record datasets (one row per record), trimmed to the complete records.
PER_RECORD_GROUPS = ("particles/all/position", "particles/all/box/edges")
CONTACT_GROUPS = ("contacts/pair", "contacts/wall")


def settings_of(rec: Recording, *, rho_max: float | None = None, max_iterations: int | None = None):
    """The CompactionSettings a `compacta compact` recording was made with (rho_max and max_iterations may be
    changed); RecordingError when the recording cannot be resumed."""
    p = rec.parameters
    missing = [k for k in SETTING_KEYS if k not in p]
    if missing:
        raise RecordingError(f"{rec.path}: not written by 'compacta compact' (no /parameters@{missing[0]}), so "
                             f"its engines are unknown; a scene script's run is continued by the script")
    lacking = [f for f in REQUIRED_FIELDS if not rec.has(f)]
    if lacking:
        raise RecordingError(f"{rec.path}: cannot be resumed without the field(s) {lacking} (recorded: "
                             f"{rec.fields})")
    if "unloading" in p:
        raise RecordingError(f"{rec.path}: a law with history (elastic unloading) cannot be resumed: its "
                             f"per-contact state is not restored")
    if p.get("die_wall") not in ("flat", "curved"):
        raise RecordingError(f"{rec.path}: /parameters@die_wall must be 'flat' or 'curved', got {p.get('die_wall')!r}")
    given = dict(BEFORE_THE_SETTING)
    given.update({name: parameters.from_recorded(setting_declaration(name), p[name]) for name in ENGINE_SETTINGS
                  if name in p})
    if rho_max is not None:
        given["rho_max"] = rho_max
    if max_iterations is not None:
        given["max_iterations"] = max_iterations
    return CompactionSettings(**given, relaxation=str(p["relaxation"]), die_curvature=p["die_wall"] == "curved",
                              fields=tuple(rec.fields))


def law_of(rec: Recording):
    """The law the recording was made with, rebuilt from its /parameters attributes (compacta.laws)."""
    return laws.from_parameters(rec.parameters, rec.path, RecordingError)


def check_steps(rec: Recording) -> int:
    """The number of complete records, each step of the run recorded once (what the replay needs)."""
    n = len(rec)
    if n == 0:
        raise RecordingError(f"{rec.path}: no complete record to resume from; start the run again")
    steps = np.asarray(rec.steps)
    if steps.shape != (n,) or not np.array_equal(steps, np.arange(n)):
        raise RecordingError(f"{rec.path}: records are not steps 0, 1, ..., {n - 1} (a recorder with every > 1?); "
                             f"only a run that recorded every step can be resumed")
    return n


def copy_complete_records(source: str, target: str, records: int, updates: dict) -> None:
    """Writes the first `records` records of `source` to `target` (atomically: built under a temporary name in
    its folder), dropping whatever a killed writer left past them, with /parameters attributes `updates`
    added. The copy is a cleanly closed file of HDF5's latest format, which the recorder appends to."""
    folder, name = os.path.split(os.path.abspath(target))
    building = os.path.join(folder, f".{name}.resuming-{os.getpid()}")
    try:
        with _open_hdf5(source) as src, h5py.File(building, "w", libver="latest") as dst:
            _copy_group(src, dst)
            for group in PER_RECORD_GROUPS:
                for column in ("step", "value"):
                    if f"{group}/{column}" in dst:
                        dst[f"{group}/{column}"].resize(records, axis=0)
            for group in dst.get("observables", {}).values():
                for column in ("step", "value"):
                    group[column].resize(records, axis=0)
            for path in CONTACT_GROUPS:
                if path not in dst:
                    continue
                g = dst[path]
                rows = int(g["start"][records - 1] + g["count"][records - 1])
                for column in g:
                    g[column].resize(records if column in ("step", "start", "count") else rows, axis=0)
            dst["compacta"].attrs["records"] = np.int64(records)
            for key, value in updates.items():
                dst["parameters"].attrs[key] = value
        os.replace(building, target)
    finally:
        if os.path.exists(building):
            os.remove(building)


def _copy_group(src: h5py.Group, dst: h5py.Group) -> None:
    # Groups are made here and their attributes copied by value: HDF5 1.10's object copy (h5py's Group.copy)
    # crashes on a group with many variable-length string attributes, such as /parameters. Datasets, with
    # their one unit attribute, are copied whole, which keeps their chunks and unlimited first dimension.
    for key, value in src.attrs.items():
        dst.attrs[key] = value
    for key, obj in src.items():
        if isinstance(obj, h5py.Group):
            _copy_group(obj, dst.create_group(key))
        else:
            src.copy(obj, dst, name=key)


def resume_scene(path, *, out=None, rho_max: float | None = None, max_iterations: int | None = None,
                 finished: bool = False) -> Scene:
    """The scene that continues the recording at `path` from its last complete record, recording into `out`
    (default: `path` itself, replaced by a copy of its complete records; the source must not be written by a
    live process any more). rho_max: a new target density (to compact a finished run further). finished: a
    recording already at rho_max is no error; its scene's punch is done at once (the campaign then analyses
    the copy instead of compacting again)."""
    path = os.fspath(path)
    out = path if out is None else os.fspath(out)
    writer = writelock.holder(path)
    if writer is not None and writer != os.getpid():
        raise ValueError(f"{path} is being written by process {writer} (lock {writelock.lock_path(path)}): resume "
                         f"only a run whose process has ended")
    # Held from before the copy until the recorder that appends to `out` takes it over (and releases it when
    # it closes): nobody else writes `out` meanwhile.
    lock = writelock.acquire(out, "recording")
    try:
        scene = _resumed_scene(path, out, rho_max, max_iterations, finished)
    finally:
        lock.release()
    return scene


def _resumed_scene(path: str, out: str, rho_max, max_iterations, finished: bool) -> Scene:
    with Recording(path) as rec:
        settings = settings_of(rec, rho_max=rho_max, max_iterations=max_iterations)
        law = law_of(rec)
        n = check_steps(rec)
        density = rec.observable("density")
        if not finished and not density[-1] < settings.rho_max * (1 - 1e-12):
            raise ValueError(f"{path}: the last record is at rho = {density[-1]:.6f}, already at rho_max = "
                             f"{settings.rho_max:g}; give a higher --rho-max to compact further")
        p = rec.parameters
        if "initial_density" in p:
            initial = float(p["initial_density"])
        elif settings.jamming_increment > 0 and settings.jamming_from > 0:
            raise RecordingError(f"{path}: has no /parameters@initial_density, which the schedule's jamming_from "
                                 f"needs to be replayed (recordings of compacta before it cannot be resumed)")
        else:
            initial = 0.0  # without jamming_from the schedule never compares the first state's density
        jammed = rec.observable("jammed").astype(int)
        retries = rec.observable("step_retries").astype(int)
        positions = rec.positions(n - 1)
        upper, lower = rec.observable("upper_punch_z")[-1], rec.observable("lower_punch_z")[-1]
        try:
            validation.state(positions, rec.radii, float(p["die_diameter"]) / 2,
                             f"{path}: the last record ({n - 1})", lower=float(lower), upper=float(upper))
        except ValueError as err:
            raise RecordingError(f"{err}; the recording is damaged, so it cannot be resumed") from None
        bed = Bed(positions=positions, radius=float(p["radius"]), die_diameter=float(p["die_diameter"]),
                  seed=int(p["seed"]) if "seed" in p else None, method=str(p.get("bed_method", "unknown")),
                  radii=rec.radii)
        resumed_at = [int(s) for s in np.atleast_1d(p.get("resumed_at_step", []))] + [n]
        updates = {"rho_max": settings.rho_max, "resumed_at_step": np.asarray(resumed_at, dtype=np.int64)}
        if settings.max_iterations is not None:
            updates["max_iterations"] = float(settings.max_iterations)
    copy_complete_records(path, out, n, updates)
    scene = build_scene(bed, law, settings, out=out, append=True)
    scene.set_plane_point(scene.wall_index("upper_punch"), (0.0, 0.0, float(upper)))
    scene.set_plane_point(scene.wall_index("lower_punch"), (0.0, 0.0, float(lower)))
    scene["punch"].replay(initial, list(map(float, density)), list(map(int, jammed)), list(map(int, retries)))
    scene.resume_at(n)
    return scene
