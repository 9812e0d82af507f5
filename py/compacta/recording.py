"""Read a compacta recording (doc/file-format.md) back as numpy arrays."""
from __future__ import annotations

import io
import os

import h5py
import numpy as np

from . import validation
from .validation import finite, integer

FORMAT_NAME = "compacta-recording"
FORMAT_VERSION = 1


# rec.at(rho=) takes the nearest record for a density inside the recorded range, or this close to its ends.
RHO_MATCH = 1e-3


class RecordingError(ValueError):
    """A file that is not a readable compacta recording, or lacks what the caller asked for."""


def _text(value):
    return value.decode() if isinstance(value, bytes) else value


def _attribute_value(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "SO":
            return [_text(v) for v in value]
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _open_hdf5(path):
    # A finished recording opens like any HDF5 file; without locking we can read a file that a writer in
    # another process holds. A file whose recorder still runs, or was killed, carries HDF5's "open for writing"
    # mark: the recorder writes in SWMR mode, and a SWMR reader sees the state of its last flush, consistent
    # (it flushes a record before it bumps /compacta@records). SWMR reading is the fallback only, because it
    # retries every metadata read that fails its checksum, for seconds, which a damaged file would pay.
    # When this process itself holds the file open (a recorder not yet closed), HDF5 insists on that handle's
    # locking flags.
    # A live writer can also be caught extending the file: HDF5 then finds the file shorter than the end its
    # superblock records, and says "truncated" before it looks at the mark, so that case reads the mark itself.
    try:
        return h5py.File(path, "r", locking=False)
    except OSError as err:
        text = str(err)
        if "already open for write" in text or ("truncated file" in text and _marked_open_for_write(path)):
            return h5py.File(path, "r", locking=False, swmr=True)
        if "locking flag" in text:
            return h5py.File(path, "r", swmr=True)
        raise


def _marked_open_for_write(path) -> bool:
    """HDF5's "open for writing" mark: bit 0 of the file consistency flags, byte 11 of a version 2 or 3
    superblock (the recorder's libver="latest" files; HDF5 File Format Specification, section II.A)."""
    try:
        with io.open(path, "rb") as f:  # this module defines its own open()
            head = f.read(12)
    except OSError:
        return False
    return len(head) == 12 and head[:8] == b"\x89HDF\r\n\x1a\n" and head[8] in (2, 3) and bool(head[11] & 1)


# /parameters attributes that compacta writes as numbers (pkg/record/Hdf5Recorder.cpp, compaction.build_scene):
# read back as anything else, the file was damaged or edited.
NUMERIC_PARAMETERS = ("m", "kappa", "youngs_modulus", "poisson_ratio", "radius", "die_diameter", "die_radius",
                      "n_particles", "strain_increment", "jamming_increment", "jamming_span", "jamming_from",
                      "jamming_ramp", "jamming_restart", "unjammed_fraction", "rho_max", "tol", "tolerance",
                      "initial_density", "seed", "max_iterations", "double_ended", "die_curvature")
# Attributes that recordings made before a setting took its one name carry under another: read as the new one.
RENAMED_PARAMETERS = {"tolerance": "tol"}

# What h5py raises on a damaged file (truncated, bit-flipped, a dataset of the wrong type or shape).
_DAMAGE = (OSError, KeyError, ValueError, TypeError, RuntimeError, IndexError, AttributeError)


class Recording:
    """One recorded compaction: `len(rec)` complete records, each a converged state."""

    def __init__(self, path: str | os.PathLike):
        self.path = os.fspath(path)
        if not os.path.exists(self.path):
            raise RecordingError(f"{self.path}: no such file")
        if os.path.isdir(self.path):
            raise RecordingError(f"{self.path} is a directory, not a recording")
        try:
            self._file = _open_hdf5(self.path)
        except OSError as err:
            raise RecordingError(f"{self.path}: not an HDF5 file ({err})") from None
        try:
            meta = self._file.get("compacta")
            if not isinstance(meta, h5py.Group) or _text(meta.attrs.get("format", "")) != FORMAT_NAME:
                raise RecordingError(f"{self.path}: not a compacta recording (no /compacta group with "
                                     f"format = '{FORMAT_NAME}')")
            version = int(np.asarray(meta.attrs.get("format_version", -1)).item())
            if version != FORMAT_VERSION:
                raise RecordingError(f"{self.path}: recording format version {version}, this reader reads "
                                     f"version {FORMAT_VERSION}")
            self._load(meta)
        except RecordingError:
            self.close()
            raise
        except _DAMAGE as err:
            self.close()
            raise RecordingError(f"{self.path}: damaged recording ({type(err).__name__}: {err})") from None

    def _load(self, meta):
        # Open every object once: a damaged object header (the latest format checksums them) fails here,
        # with the file's name, rather than later in an analysis.
        self._file.visititems(lambda name, obj: None)
        try:
            records = int(np.asarray(meta.attrs.get("records", 0)).item())
        except (TypeError, ValueError):
            raise RecordingError(f"{self.path}: /compacta@records is not an integer") from None
        if records < 0:
            raise RecordingError(f"{self.path}: /compacta@records = {records} is negative (damaged file)")
        self._records = records
        self.parameters = {k: _attribute_value(v) for k, v in self._require("parameters").attrs.items()}
        for old, new in RENAMED_PARAMETERS.items():
            if old in self.parameters and new not in self.parameters:
                self.parameters[new] = self.parameters[old]
        for key, value in self.parameters.items():
            if isinstance(value, float) and not np.isfinite(value):
                raise RecordingError(f"{self.path}: /parameters@{key} is {value} (damaged file)")
            if key in NUMERIC_PARAMETERS and (isinstance(value, (str, bool)) or not isinstance(value, (int, float))):
                raise RecordingError(f"{self.path}: /parameters@{key} is {value!r}, not a number (damaged file, or "
                                     f"not written by compacta)")
        params = self._file["parameters"]
        self.wall_names = [_text(v) for v in params["wall_names"][()]] if "wall_names" in params else []
        self.wall_kinds = [_text(v) for v in params["wall_kinds"][()]] if "wall_kinds" in params else []
        self.radii = np.asarray(self._require("particles/all/radius")[()], dtype=float)
        if self.radii.ndim != 1 or not np.all(np.isfinite(self.radii)) or np.any(self.radii <= 0):
            raise RecordingError(f"{self.path}: /particles/all/radius is not a list of positive finite radii")
        self._check_lengths()
        self._check_offsets()
        self.observables = {}
        if "observables" in self._file:
            for name, group in self._file["observables"].items():
                values = np.asarray(group["value"][: self._records], dtype=float)
                bad = np.flatnonzero(~np.isfinite(values))
                if bad.size:
                    raise RecordingError(f"{self.path}: observable '{name}' is {values[bad[0]]} at record "
                                         f"{int(bad[0])} (damaged file)")
                self.observables[name] = values
        self.steps = self._find_steps()

    def _check_lengths(self):
        """Every per-record dataset holds at least /compacta@records rows: else the counter lies (the file
        was damaged, or written by something else)."""
        per_record = ["particles/all/position/step", "particles/all/position/value"]
        for kind in ("pair", "wall"):
            per_record += [f"contacts/{kind}/{c}" for c in ("step", "start", "count")]
        if "observables" in self._file:
            for name in self._file["observables"]:
                per_record += [f"observables/{name}/step", f"observables/{name}/value"]
        for path in per_record:
            if path in self._file and self._file[path].shape[0] < self._records:
                raise RecordingError(f"{self.path}: /compacta@records = {self._records} but /{path} has only "
                                     f"{self._file[path].shape[0]} rows (damaged or truncated file)")

    def _check_offsets(self):
        """Each record's contacts follow the previous record's: start[0] = 0, start[k] = start[k-1] + count[k-1],
        and the last record ends inside the columns. A start or count that says otherwise (a damaged file) would
        read another record's contacts, or none, without complaint."""
        for kind in ("pair", "wall"):
            group = self._file.get(f"contacts/{kind}")
            if not isinstance(group, h5py.Group) or "start" not in group or "count" not in group or not self._records:
                continue
            start = np.asarray(group["start"][: self._records], dtype=np.int64)
            count = np.asarray(group["count"][: self._records], dtype=np.int64)
            expected = np.concatenate(([0], np.cumsum(count)[:-1]))
            bad = np.flatnonzero((count < 0) | (start != expected))
            if bad.size:
                k = int(bad[0])
                what = f"count[{k}] = {count[k]}" if count[k] < 0 else \
                    f"start[{k}] = {start[k]}, where record {k - 1} ends at row {expected[k]}" if k else \
                    f"start[0] = {start[0]}, not 0"
                raise RecordingError(f"{self.path}: /contacts/{kind}/{what.split('[')[0]}: {what} (damaged file)")
            rows = int(start[-1] + count[-1])
            for name, column in group.items():
                if name not in ("step", "start", "count") and isinstance(column, h5py.Dataset) \
                        and column.shape[0] < rows:
                    raise RecordingError(f"{self.path}: /contacts/{kind}/{name} has {column.shape[0]} rows, but the "
                                         f"records' counts add up to {rows} (damaged or truncated file)")

    def _check_state(self, k: int, x: np.ndarray) -> None:
        """Record k's centres lie inside the die and between its punches (validation.inside_die): a bit flip
        in a coordinate puts a sphere metres away, which nothing else would notice."""
        if "die" not in self.wall_names or "die_radius" not in self.parameters:
            return
        bounds = [self.observables[name][k] if name in self.observables else None
                  for name in ("lower_punch_z", "upper_punch_z")]
        try:
            validation.inside_die(x, float(self.parameters["die_radius"]), "", *bounds)
        except ValueError as err:
            raise RecordingError(f"{self.path}: record {k} of /particles/all/position/value{err} (damaged "
                                 f"file)") from None

    def _check_indices(self, kind: str, k: int, out: dict) -> None:
        """Record k's particle and wall indices name particles and walls of this recording."""
        limits = {"i": self.n_particles, "j": self.n_particles, "particle": self.n_particles}
        if self.wall_names:
            limits["wall"] = len(self.wall_names)
        for name, limit in limits.items():
            if name not in out or not len(out[name]):
                continue
            v = out[name]
            bad = np.flatnonzero((v < 0) | (v >= limit))
            if bad.size:
                raise RecordingError(f"{self.path}: /contacts/{kind}/{name} of record {k} holds {int(v[bad[0]])}, "
                                     f"outside 0..{limit - 1} ({bad.size} such entries; damaged file)")

    # -- context manager / cleanup
    def close(self):
        if getattr(self, "_file", None) is not None:
            self._file.close()
            self._file = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __len__(self):
        return self._records

    def __repr__(self):
        """A summary: N, law, walls, the density and pressure range, the last record's contacts."""
        from .inspection import recording_summary  # heavy: compacta.inspection imports scipy
        if self._file is None:
            return f"Recording({self.path!r}, closed)"
        return recording_summary(self)

    # -- states (compacta.inspection): rec[k], rec.at(rho=0.8), iteration
    def __getitem__(self, k):
        """Record k as a compacta.inspection.State (negative k counts from the end); a slice gives a list."""
        from .inspection import state_of_record  # heavy: compacta.inspection imports scipy
        self._require_open()
        if isinstance(k, slice):
            return [state_of_record(self, i) for i in range(*k.indices(self._records))]
        if not isinstance(k, (int, np.integer)) or isinstance(k, bool):
            raise TypeError(f"records are indexed by integers, got {type(k).__name__}")
        return state_of_record(self, int(k))

    def __iter__(self):
        for k in range(self._records):
            yield self[k]

    def at(self, *, rho: float | None = None, step: int | None = None, **options):
        """The State at the recorded density nearest `rho` (a ValueError outside the recorded range), or at
        recorded step `step` (steps count from 0, as everywhere in compacta). options (eps_tol, gap_in_radii)
        go to the State."""
        from .inspection import state_of_record  # heavy: compacta.inspection imports scipy
        if (rho is None) == (step is None):
            raise ValueError("give exactly one of rho= or step=")
        self._require_open()
        if self._records == 0:
            raise RecordingError(f"{self.path}: the recording has no complete records")
        if rho is not None:
            density = self.observable("density")
            target = finite("rho", rho)
            low, high = float(density.min()), float(density.max())
            if not low - RHO_MATCH <= target <= high + RHO_MATCH:
                raise ValueError(f"{self.path}: rho = {rho} is outside the recorded densities {low:.4f}..{high:.4f} "
                                 f"(records 0..{self._records - 1})")
            return state_of_record(self, int(np.argmin(np.abs(density - target))), **options)
        step = integer("step", step)
        found = np.flatnonzero(np.asarray(self.steps) == step)
        if found.size == 0:
            raise KeyError(f"step {step} was not recorded (recorded steps {int(self.steps[0])}..{int(self.steps[-1])})")
        return state_of_record(self, int(found[0]), **options)

    @property
    def n_particles(self) -> int:
        return int(self.radii.shape[0])

    @property
    def fields(self) -> list[str]:
        return list(self.parameters.get("fields", []))

    def has(self, field: str) -> bool:
        return field in self.fields

    # -- per-record data
    def positions(self, k: int) -> np.ndarray:
        k = self._index(k)
        try:
            x = np.asarray(self._require("particles/all/position/value", "positions")[k], dtype=float)
        except _DAMAGE as err:
            raise RecordingError(f"{self.path}: record {k} of /particles/all/position cannot be read "
                                 f"({type(err).__name__}: {err})") from None
        if x.shape != (self.n_particles, 3) or not np.all(np.isfinite(x)):
            raise RecordingError(f"{self.path}: record {k} of /particles/all/position is not {self.n_particles} "
                                 f"finite positions (damaged file)")
        self._check_state(k, x)
        return x

    def pair_contacts(self, k: int) -> dict:
        return self._contacts("pair", k, "contacts", ("i", "j", "overlap", "force", "contact_radius", "normal"))

    def wall_contacts(self, k: int) -> dict:
        return self._contacts("wall", k, "walls",
                              ("particle", "wall", "delta", "overlap", "force", "contact_radius", "normal"))

    def observable(self, name: str) -> np.ndarray:
        if name not in self.observables:
            raise RecordingError(f"{self.path}: no observable '{name}' (recorded: {sorted(self.observables)})")
        return self.observables[name]

    # -- internals
    def _require_open(self):
        if self._file is None:
            raise RecordingError(f"{self.path}: the recording was closed; open it again (compacta.open) to read it")

    def _require(self, path: str, field: str | None = None):
        self._require_open()
        if path not in self._file:
            what = f" (record it with the '{field}' field)" if field else ""
            raise RecordingError(f"{self.path}: missing /{path}{what}")
        return self._file[path]

    def _index(self, k: int) -> int:
        index = k + self._records if k < 0 else k
        if not 0 <= index < self._records:
            raise IndexError(f"record {k} out of range: the recording has {self._records} records "
                             f"(0 to {self._records - 1}, or -{self._records} to -1 from the end)")
        return index

    def _find_steps(self) -> np.ndarray:
        for path in ("observables/density/step", "particles/all/position/step", "contacts/pair/step",
                     "contacts/wall/step"):
            if path in self._file:
                return np.asarray(self._file[path][: self._records])
        for group in self.observables:
            return np.asarray(self._file[f"observables/{group}/step"][: self._records])
        return np.zeros(0, dtype=np.int64)

    def _contacts(self, kind: str, k: int, field: str, names) -> dict:
        k = self._index(k)
        group = self._require(f"contacts/{kind}", field)
        try:
            start = int(group["start"][k])
            count = int(group["count"][k])
            # Optional columns (a law with history adds its per-contact state) are read as they come.
            names = (*names, *sorted(set(group) - set(names) - {"step", "start", "count"}))
            out = {name: np.asarray(group[name][start:start + count]) for name in names}
        except _DAMAGE as err:
            raise RecordingError(f"{self.path}: record {k} of /contacts/{kind} cannot be read "
                                 f"({type(err).__name__}: {err})") from None
        if start < 0 or count < 0 or any(len(v) != count for v in out.values()):
            raise RecordingError(f"{self.path}: record {k} of /contacts/{kind} points outside its columns "
                                 f"(start {start}, count {count}; damaged or truncated file)")
        for name, v in out.items():
            if v.dtype.kind == "f" and not np.all(np.isfinite(v)):
                raise RecordingError(f"{self.path}: /contacts/{kind}/{name} of record {k} holds NaN or inf "
                                     f"(damaged file)")
        self._check_indices(kind, k, out)
        return out


def open(path) -> Recording:  # noqa: A001 - mirrors h5py.File / builtins.open on purpose
    """Open a compacta recording for reading."""
    return Recording(path)
