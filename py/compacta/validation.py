"""Checks of what a user hands compacta before any work starts: output paths, beds, numeric options, the
memory a scene needs, and the warnings where the model leaves its range (doc/architecture.md, "Bad input").

Every check raises ValueError with one line naming the parameter or the file; warnings are returned as
strings for the caller to print."""
from __future__ import annotations

import math
import os
import tempfile

import numpy as np

from . import parameters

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
# The solvers count their iterations per step in a C++ int.
MAX_ITERATIONS = 2 ** 31 - 1
# Beyond this largest overlap gamma/R (a pair's, or a wall's mirrored one) the run is far outside the
# small-overlap contact laws, whatever its density: a single sphere squeezed to rho = 0.05 reaches 1.43. The
# 200-sphere bed of a 3 mm die reaches 0.37 by rho = 0.70 and 0.68 by 0.90 (`compacta compact --n 200 --diameter
# 3e-3 --radius 220e-6 --rho-max 0.7`), so the warning is kept for overlaps of more than half the radius rather
# than printed on every small run.
OVERLAP_MODEL_LIMIT = 0.5
# The recorder builds a file under `.NAME.creating-PID` and locks it as `.NAME.lock`: the longest name the
# folder takes, less this, is the longest output name.
TEMPORARY_NAME_EXTRA = len("..creating-") + 10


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


def declared(name: str, value, entry: dict):
    """value checked against an engine parameter's C++ declaration (compacta.parameters): its type, and its range
    or choices; ValueError naming `name` (an option, a table key) otherwise. None passes for an optional field."""
    if value is None and entry["optional"]:
        return None
    kind = entry["type"]
    if kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{name} must be true or false, got {value!r}")
        return bool(value)
    if kind == "str":
        if value not in entry["choices"]:
            raise ValueError(f"{name} must be one of {', '.join(map(repr, entry['choices']))}, got {value!r}")
        return value
    x = integer(name, value) if kind == "int" else finite(name, value)
    if not parameters.contains(entry, x):
        limits = parameters.range_text(entry)
        raise ValueError(f"{name} must {'lie in' if limits[0] in '([' else 'be'} {limits}, got {value!r}")
    return x


# ---- paths -----------------------------------------------------------------------------------------

def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


# Files this process reads and must never write, whoever asks: the scene script `compacta run` runs (a
# script's Hdf5Recorder(sys.argv[1]) with `compacta run die.py die.py`, or Hdf5Recorder(__file__)).
_PROTECTED: dict[str, str] = {}


def protect(path, what: str) -> None:
    """From now on output_path refuses `path` (`what` names it in the message)."""
    _PROTECTED[os.path.realpath(os.fspath(path))] = what


def output_path(path, what: str = "--out", inputs=()) -> str:
    """A path compacta may create or overwrite: a regular file (or none yet) in a writable folder, and not
    one of `inputs` (nor a file protect() named). Creates nothing that stays: the folder is probed with a
    temporary file."""
    if path is None or str(path) == "":
        raise ValueError(f"{what}: give a file name")
    path = os.fspath(path)
    for source in inputs:
        if source is not None and os.path.exists(path) and _same_file(path, os.fspath(source)):
            raise ValueError(f"{what} {path} is also the input {source}: writing it would destroy the input")
    protected = _PROTECTED.get(os.path.realpath(path))
    if protected is not None:
        raise ValueError(f"{what} {path} is {protected}: writing it would destroy it")
    if os.path.isdir(path):
        raise ValueError(f"{what} {path} is a directory; give a file name")
    if os.path.exists(path) and not os.path.isfile(path):
        raise ValueError(f"{what} {path} exists and is not a regular file")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ValueError(f"{what} {path}: folder {folder} does not exist")
    name = os.path.basename(path).encode()
    try:
        longest = os.pathconf(folder, "PC_NAME_MAX") - TEMPORARY_NAME_EXTRA
    except (OSError, ValueError):
        longest = 255 - TEMPORARY_NAME_EXTRA
    if len(name) > longest:
        raise ValueError(f"{what}: the file name is {len(name)} bytes long, more than the {longest} this folder "
                         f"allows for it (with the temporary name it is built under); give a shorter name")
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise ValueError(f"{what} {path} is not writable")
    _probe_writable(folder, f"{what} {path}: cannot write in folder {folder}")
    return path


HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def not_foreign(path, what: str) -> None:
    """ValueError if `path` holds something other than an HDF5 file (a script, notes): a recorder would
    replace it. An empty file or a missing one is fine. HDF5 finds its signature at offset 0 or after a user
    block of 512, 1024, 2048, ... bytes."""
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as f:
            offset = 0
            while offset + 8 <= size:
                f.seek(offset)
                if f.read(8) == HDF5_SIGNATURE:
                    return
                offset = 512 if offset == 0 else 2 * offset
    except OSError:
        return
    if size:
        raise ValueError(f"{what} {path} exists and is not an HDF5 file: refusing to overwrite it with a recording "
                         f"(remove it first if it is no longer needed)")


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
    centres_apart(x, float(np.min(radii)), source)


def state(positions, radii, die_radius: float, source: str, lower=None, upper=None) -> None:
    """A state in the die, compressed or not (a resumed record, the spheres of Scene.die or add_spheres):
    ValueError unless every centre lies inside the die and between the punches, and no two centres are closer
    than the smaller radius. Compression presses spheres into the walls and into each other, but a centre on
    the far side of a wall, or an overlap beyond R, is no state any law describes: it is a damaged or
    mistyped input."""
    x = np.asarray(positions, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3 or not np.all(np.isfinite(x)):
        raise ValueError(f"{source}: positions must be finite (N, 3) coordinates")
    inside_die(x, die_radius, source, lower, upper)
    centres_apart(x, float(np.min(radii)), source)


def inside_die(x, die_radius: float, source: str, lower=None, upper=None) -> None:
    """The cheap half of state() (what the reader checks on every record): every centre inside the die and
    between the punches that are given."""
    radial = np.hypot(x[:, 0], x[:, 1])
    outside = np.flatnonzero(~(radial < die_radius))
    if outside.size:
        i = int(outside[np.argmax(radial[outside])])
        raise ValueError(f"{source}: sphere {i} has its centre at r = {radial[i]:.4g} m from the axis, outside "
                         f"the die (radius {die_radius:.4g} m); {outside.size} sphere(s) outside")
    for bound, name, beyond in ((lower, "lower", x[:, 2] <= (lower or 0.0)),
                                (upper, "upper", x[:, 2] >= (upper or 0.0))):
        bad = np.flatnonzero(beyond) if bound is not None else np.zeros(0, int)
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"{source}: sphere {i} has its centre at z = {x[i, 2]:.4g} m, beyond the {name} punch "
                             f"(z = {bound:.4g} m); {bad.size} sphere(s) beyond it")


def centres_apart(x, r: float, source: str, others=None) -> None:
    """ValueError if two centres of x (or one of x and one of `others`) are closer than r."""
    if len(x) == 0:
        return
    from scipy.spatial import cKDTree  # heavy: scipy, for this check only
    tree = cKDTree(x)
    if others is not None and len(others):
        near = cKDTree(others).query_ball_tree(tree, r)
        for j, hits in enumerate(near):
            if hits:
                i = hits[0]
                d = float(np.linalg.norm(np.asarray(others)[j] - x[i]))
                raise ValueError(f"{source}: the new sphere {j} has its centre {d:.3g} m from sphere {i}, less "
                                 f"than R = {r:.3g} m (coincident or overlapping by more than R)")
    pairs = tree.query_pairs(r, output_type="ndarray")  # centres closer than R: overlap > R
    if len(pairs):
        i, j = (int(v) for v in pairs[0])
        d = float(np.linalg.norm(x[i] - x[j]))
        raise ValueError(f"{source}: spheres {i} and {j} have centres {d:.3g} m apart, less than R = {r:.3g} m "
                         f"(coincident or overlapping by more than R); {len(pairs)} such pair(s)")


# ---- laws, options, memory -------------------------------------------------------------------------

def stiffness(name: str, value, radius: float, length_power: int = 2) -> float:
    """A law's stiffness (kappa or E [Pa]: length_power 2; a spring constant [N/m]: 1): positive, finite, and with
    forces stiffness (2R)^length_power inside double precision's comfortable range."""
    v = finite(name, value, 0.0)
    scale = v * (2 * radius) ** length_power
    low, high = FORCE_SCALE_RANGE
    if not low <= scale <= high:
        raise ValueError(f"{name} {value!r}: the force scale {name} (2R)^{length_power} = {scale:.3g} N lies outside "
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
    try:
        side = die_diameter / (2 * radius) + 1
        height = max(n * (4 / 3) * radius ** 3 / ((die_diameter / 2) ** 2 * density), 2 * radius)
        layers = height / (2 * radius) + 1
        return float(n) * BYTES_PER_SPHERE + 2 * BYTES_PER_CELL * side * side * layers
    except (OverflowError, ZeroDivisionError):  # lengths near the limits of double precision: no machine has it
        return math.inf


def memory(n: int, die_diameter: float, radius: float, what: str = "the scene") -> None:
    need = memory_estimate(n, die_diameter, radius)
    have = available_memory()
    if not math.isfinite(need):
        raise ValueError(f"{what} (N = {n}, D = {die_diameter:g} m, R = {radius:g} m) would need more memory than "
                         f"any machine has (GB beyond double precision); check --n, --diameter and --radius")
    if need > 0.8 * have:
        raise ValueError(f"{what} (N = {n}, D = {die_diameter:g} m, R = {radius:g} m) needs about "
                         f"{need / 1e9:.3g} GB, more than the {have / 1e9:.3g} GB available; check --n, "
                         f"--diameter and --radius")


def _punch_increment(name: str, increment: float, rho0: float | None, rho_max: float) -> None:
    """A punch strain per step (0: none) at least MIN_INCREMENT, reaching rho_max from rho0 in at most MAX_STEPS
    steps."""
    if increment == 0:
        return
    if increment < MIN_INCREMENT:
        raise ValueError(f"{name} {increment:g} is below {MIN_INCREMENT:g}")
    steps = steps_estimate(rho0, rho_max, increment) if rho0 is not None else 0.0
    if steps > MAX_STEPS:
        raise ValueError(f"{name} {increment:g}: reaching rho = {rho_max:g} from {rho0:.4f} would take "
                         f"{steps:.3g} steps, more than {MAX_STEPS}")


def cli_name(key: str) -> str:
    """A setting's name in a message: its command-line option (rho_max -> --rho-max)."""
    return "--" + key.replace("_", "-")


def compaction(settings, rho0: float | None, name=cli_name) -> list[str]:
    """Checks a CompactionSettings against the declarations of its engine settings (settings.declaration) and
    against the bed's initial density (None: not known yet, as when a campaign table is read; the checks
    against it wait for the bed); returns the warnings to print. name(key) names a setting in the messages (the
    CLI's options; a campaign table's keys)."""
    warnings = []
    for key in settings.ENGINE_SETTINGS:
        declared(name(key), getattr(settings, key), settings.declaration(key))
    if settings.max_iterations is not None:
        integer(name("max_iterations"), settings.max_iterations, 1, MAX_ITERATIONS)
    rho_max = settings.rho_max
    if not rho_max > 0:
        raise ValueError(f"{name('rho_max')} must be > 0: a compaction needs a target density, got {rho_max!r}")
    if rho0 is not None and rho_max <= rho0:
        raise ValueError(f"{name('rho_max')} {rho_max:g} is not above the bed's initial density rho0 = {rho0:.4f}: "
                         f"there is nothing to compact")
    if rho_max > DENSITY_MODEL_LIMIT:
        warnings.append(f"warning: {name('rho_max')} {rho_max:g} is beyond {DENSITY_MODEL_LIMIT}: overlaps grow past "
                        f"gamma/R ~ 0.3, where the small-overlap contact laws no longer hold"
                        + (" and a density above 1 means spheres overlap more than the die holds"
                           if rho_max > 1 else ""))
    _punch_increment(name("strain_increment"), settings.strain_increment, rho0, rho_max)
    # The schedule lasts until jamming, which is not known in advance: at worst to rho_max.
    _punch_increment(name("jamming_increment"), settings.jamming_increment, rho0, rho_max)
    return warnings


def overlap_warning(max_overlap_ratio: float, density=None) -> str | None:
    """The warning for a run whose largest overlap gamma/R passed OVERLAP_MODEL_LIMIT, whatever its density."""
    if not max_overlap_ratio > OVERLAP_MODEL_LIMIT:
        return None
    at = f" (first at rho = {density:.4f})" if density is not None else ""
    return (f"warning: the largest overlap reached gamma/R = {max_overlap_ratio:.3g}{at}, beyond "
            f"{OVERLAP_MODEL_LIMIT}: the small-overlap contact laws no longer hold there, so the stresses past that "
            f"point are outside the model")


def law(name: str, options, radius: float) -> None:
    """The parameters of the law `name` (compacta.laws), read from the parsed options (options.KEYWORD), each
    in its declared range and a stiffness also against double precision's force range; ValueError names the
    option (--KEYWORD), or the law when the registry does not know it."""
    from . import laws  # needs the compiled engine, which the other checks do not
    for p in laws.parameters(name):
        option, value = f"--{p['keyword']}", getattr(options, p["keyword"])
        if p["stiffness"]:
            stiffness(option, value, radius, laws.STIFFNESS_LENGTH_POWER[p["unit"]])
        else:
            finite(option, value, p["low"], p["high"], low_open=not p["low_included"],
                   high_open=not p["high_included"])


# ---- analysis --------------------------------------------------------------------------------------

# Bonds of the bond-order statistics reach cutoff (R_i + R_j): past 2 they take in the second neighbour shell
# and beyond, and every state reads as crystalline.
MAX_CUTOFF = 2.0


def analysis_settings(eps_tol, gap_in_radii, bins, cutoff, name=lambda key: key) -> None:
    """The numeric settings of stats.analyze, checked the same for the API, `compacta analyze` and a campaign
    table's [analysis]; name(key) names a setting in the messages."""
    finite(name("eps_tol"), eps_tol, 0.0, 0.5, low_open=False)
    finite(name("gap_in_radii"), gap_in_radii, 0.0, 1e4, low_open=False)
    integer(name("bins"), bins, 4, 10_000)  # the order-3 fabric fit has three coefficients
    finite(name("cutoff"), cutoff, 0.0, MAX_CUTOFF, high_open=False)


def analysis_options(args) -> None:
    """The numeric options of `compacta analyze`."""
    names = {"gap_in_radii": "--gap"}
    analysis_settings(args.eps_tol, args.gap, args.bins, args.cutoff, lambda key: names.get(key, cli_name(key)))
    integer("--state-figures", args.state_figures, 0)
    if isinstance(args.states, list) and not args.states:
        raise ValueError("--states: give 'auto', 'all' or at least one record index")
