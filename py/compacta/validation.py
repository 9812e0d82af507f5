"""Checks of what a user hands compacta before any work starts: output paths, beds, numeric options, the
memory a scene needs, and the warnings where the model leaves its range (doc/architecture.md, "Bad input").

Every check raises ValueError with one line naming the parameter or the file; warnings are returned as
strings for the caller to print."""
from __future__ import annotations

import math
import os
import tempfile

import numpy as np

# Stiffness times (2R)^2 [N] outside this range leaves contact forces near the limits of double precision
# (forces at gamma/2R = 1e-9 are ~1e-14 of it), so the recorded forces and stresses would lose digits.
FORCE_SCALE_RANGE = (1e-250, 1e250)
# The solvers and the punch work in relative units, so any increment works in principle; below this the run
# would take more steps than compaction.run_compaction allows (1e6) for any useful density range.
MIN_INCREMENT = 1e-7
MAX_STEPS = 1_000_000
# Above this target density the overlaps grow to gamma/R ~ 0.3 and more: the contact laws of SPEC 1 are
# small-overlap laws, and the relative density counts the overlapping lenses twice.
DENSITY_MODEL_LIMIT = 0.95


def finite(name: str, value, low=None, high=None, *, low_open=True, high_open=True) -> float:
    """value as a float, ValueError naming `name` unless it is finite and inside (low, high)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (x <= low if low_open else x < low):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {low:g}, got {value!r}")
    if high is not None and (x >= high if high_open else x > high):
        raise ValueError(f"{name} must be {'<' if high_open else '<='} {high:g}, got {value!r}")
    return x


def integer(name: str, value, low=None, high=None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if low is not None and value < low:
        raise ValueError(f"{name} must be >= {low}, got {value}")
    if high is not None and value > high:
        raise ValueError(f"{name} must be <= {high}, got {value}")
    return int(value)


# ---- paths -----------------------------------------------------------------------------------------

def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def output_path(path, what: str = "--out", inputs=()) -> str:
    """A path compacta may create or overwrite: a regular file (or none yet) in a writable folder, and not
    one of `inputs`. Creates nothing that stays: the folder is probed with a temporary file."""
    if path is None or str(path) == "":
        raise ValueError(f"{what}: give a file name")
    path = os.fspath(path)
    for source in inputs:
        if source is not None and os.path.exists(path) and _same_file(path, os.fspath(source)):
            raise ValueError(f"{what} {path} is also the input {source}: writing it would destroy the input")
    if os.path.isdir(path):
        raise ValueError(f"{what} {path} is a directory; give a file name")
    if os.path.exists(path) and not os.path.isfile(path):
        raise ValueError(f"{what} {path} exists and is not a regular file")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ValueError(f"{what} {path}: folder {folder} does not exist")
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise ValueError(f"{what} {path} is not writable")
    _probe_writable(folder, f"{what} {path}: cannot write in folder {folder}")
    return path


def output_folder(path, what: str = "--plots") -> str:
    """A folder compacta may write figures into: an existing writable folder, or one it can create."""
    path = os.fspath(path)
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"{what} {path} exists and is not a folder")
    parent = path if os.path.isdir(path) else os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise ValueError(f"{what} {path}: folder {parent} does not exist")
    _probe_writable(parent, f"{what} {path}: cannot write in {parent}")
    return path


def _probe_writable(folder: str, message: str) -> None:
    """ValueError(message + the reason) unless a file can be created in folder (permissions alone do not tell:
    read-only mounts, /proc)."""
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".compacta-probe-"):
            pass
    except OSError as err:
        raise ValueError(f"{message} ({err.strerror or err})") from None


def input_file(path, what: str) -> str:
    path = os.fspath(path)
    if os.path.isdir(path):
        raise ValueError(f"{what} {path} is a directory, not a file")
    if not os.path.exists(path):
        raise ValueError(f"{what} {path}: no such file")
    if not os.access(path, os.R_OK):
        raise ValueError(f"{what} {path} is not readable")
    return path


# ---- beds ------------------------------------------------------------------------------------------

def bed(b, source: str = "bed") -> None:
    """ValueError unless every sphere lies inside the die (radial and above the floor) and no two spheres
    overlap by more than half their reach (coincident or nearly coincident centres: no law holds there)."""
    x = b.positions
    r, rd = b.radius, b.die_diameter / 2
    if b.n == 0:
        raise ValueError(f"{source}: the bed has no spheres")
    slack = 1e-6 * r  # deposition places spheres in contact with the wall up to round-off
    radii = getattr(b, "radii", None)
    radii = r if radii is None else radii
    radial = np.hypot(x[:, 0], x[:, 1]) + radii
    outside = np.flatnonzero(radial > rd + slack)
    if outside.size:
        i = int(outside[np.argmax(radial[outside])])
        raise ValueError(f"{source}: sphere {i} reaches r = {radial[i]:.4g} m, outside the die "
                         f"(radius {rd:.4g} m); {outside.size} sphere(s) outside")
    below = np.flatnonzero(x[:, 2] - radii < -slack)
    if below.size:
        i = int(below[np.argmin(x[below, 2])])
        raise ValueError(f"{source}: sphere {i} at z = {x[i, 2]:.4g} m reaches below the lower punch (z = 0); "
                         f"{below.size} sphere(s) below")
    from scipy.spatial import cKDTree
    pairs = cKDTree(x).query_pairs(r, output_type="ndarray")  # centres closer than R: overlap > R
    if len(pairs):
        i, j = (int(v) for v in pairs[0])
        d = float(np.linalg.norm(x[i] - x[j]))
        raise ValueError(f"{source}: spheres {i} and {j} have centres {d:.3g} m apart, less than R = {r:.3g} m "
                         f"(coincident or overlapping by more than R); {len(pairs)} such pair(s)")


# ---- laws, options, memory -------------------------------------------------------------------------

def stiffness(name: str, value, radius: float) -> float:
    """kappa or E: positive, finite, and with forces kappa (2R)^2 inside double precision's comfortable range."""
    v = finite(name, value, 0.0)
    scale = v * (2 * radius) ** 2
    low, high = FORCE_SCALE_RANGE
    if not low <= scale <= high:
        raise ValueError(f"{name} {value!r}: the force scale {name} (2R)^2 = {scale:.3g} N lies outside "
                         f"[{low:g}, {high:g}] N, where double precision no longer resolves the contact forces")
    return v


def steps_estimate(rho0: float, rho_max: float, increment: float) -> float:
    """Punch steps from rho0 to rho_max with a strain `increment` of the gap per step."""
    if rho_max <= rho0:
        return 0.0
    return math.log(rho_max / rho0) / -math.log1p(-increment)


def available_memory() -> int:
    """Bytes this process may still allocate: MemAvailable, or the physical memory if that is unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


BYTES_PER_SPHERE = 8_000  # positions, candidates, contacts, solver vectors, recorder buffers (upper bound)
BYTES_PER_CELL = 24       # one empty std::vector<int> per cell of the deposition and collider grids


def memory_estimate(n: int, die_diameter: float, radius: float, density: float = 0.55) -> float:
    """Bytes a deposition and compaction of n spheres needs, roughly: per-sphere state plus the cell grids
    (cells of 2R over the die cross-section, one layer per 2R of bed height)."""
    side = die_diameter / (2 * radius) + 1
    height = max(n * (4 / 3) * radius ** 3 / ((die_diameter / 2) ** 2 * density), 2 * radius)
    layers = height / (2 * radius) + 1
    return float(n) * BYTES_PER_SPHERE + 2 * BYTES_PER_CELL * side * side * layers


def memory(n: int, die_diameter: float, radius: float, what: str = "the scene") -> None:
    need = memory_estimate(n, die_diameter, radius)
    have = available_memory()
    if need > 0.8 * have:
        raise ValueError(f"{what} (N = {n}, D = {die_diameter:g} m, R = {radius:g} m) needs about "
                         f"{need / 1e9:.3g} GB, more than the {have / 1e9:.3g} GB available; check --n, "
                         f"--diameter and --radius")


def _punch_increment(name: str, value, rho0: float, rho_max: float, zero: str | None = None) -> None:
    """A punch strain per step in (0, 0.5) (or exactly 0 when `zero` says what 0 means), at least MIN_INCREMENT,
    and reaching rho_max from rho0 in at most MAX_STEPS steps."""
    increment = finite(name, value, 0.0, 0.5, low_open=zero is None)
    if increment == 0:
        return
    if increment < MIN_INCREMENT:
        raise ValueError(f"{name} {increment:g} is below {MIN_INCREMENT:g}" + (f" (0: {zero})" if zero else ""))
    steps = steps_estimate(rho0, rho_max, increment)
    if steps > MAX_STEPS:
        raise ValueError(f"{name} {increment:g}: reaching rho = {rho_max:g} from {rho0:.4f} would take "
                         f"{steps:.3g} steps, more than {MAX_STEPS}")


def compaction(settings, rho0: float) -> list[str]:
    """Checks a CompactionSettings against the bed's initial density; returns the warnings to print."""
    warnings = []
    rho_max = finite("--rho-max", settings.rho_max, 0.0, 2.0)
    if rho_max <= rho0:
        raise ValueError(f"--rho-max {rho_max:g} is not above the bed's initial density rho0 = {rho0:.4f}: "
                         f"there is nothing to compact")
    if rho_max > DENSITY_MODEL_LIMIT:
        warnings.append(f"warning: --rho-max {rho_max:g} is beyond {DENSITY_MODEL_LIMIT}: overlaps grow past "
                        f"gamma/R ~ 0.3, where the small-overlap contact laws no longer hold"
                        + (" and a density above 1 means spheres overlap more than the die holds"
                           if rho_max > 1 else ""))
    _punch_increment("--strain-increment", settings.strain_increment, rho0, rho_max)
    # The schedule lasts until jamming, which is not known in advance: at worst to rho_max.
    _punch_increment("--jamming-increment", settings.jamming_increment, rho0, rho_max, zero="no jamming schedule")
    finite("--jamming-span", settings.jamming_span, 0.0, 1.0, low_open=False)
    finite("--jamming-from", settings.jamming_from, 0.0, 2.0, low_open=False)
    finite("--jamming-ramp", settings.jamming_ramp, 1.0, 16.0, low_open=False, high_open=False)
    finite("--unjammed-fraction", settings.unjammed_fraction, 0.0, 0.5, low_open=False, high_open=False)
    finite("--tol", settings.tol, 0.0, 1.0)
    if settings.max_iterations is not None:
        integer("--max-iterations", settings.max_iterations, 1)
    return warnings


def law(name: str, *, m, kappa, E, nu, radius: float) -> None:
    if name == "storakers":
        finite("--m", m, 1.0, 1e6, low_open=False)
        stiffness("--kappa", kappa, radius)
    elif name == "hertz":
        stiffness("--E", E, radius)
        finite("--nu", nu, -1.0, 0.5)


# ---- analysis --------------------------------------------------------------------------------------

def analysis_options(args) -> None:
    """The numeric options of `compacta analyze`."""
    finite("--eps-tol", args.eps_tol, 0.0, 0.5, low_open=False)
    finite("--gap", args.gap, 0.0, 1e4, low_open=False)
    integer("--bins", args.bins, 4, 10_000)  # the order-3 fabric fit has three coefficients
    integer("--state-figures", args.state_figures, 0)
    if isinstance(args.states, list) and not args.states:
        raise ValueError("--states: give 'auto', 'all' or at least one record index")
