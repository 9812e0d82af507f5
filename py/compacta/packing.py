"""Ballistic (drop-and-roll) deposition, SPEC 6, and the measures of a deposited bed.

`deposit(n, die_diameter, radius, seed, radius_spread=0, radius_distribution="uniform")` runs the C++
deposition (pkg/packing) and returns a `Bed`; a radius spread makes it polydisperse (`Bed.radii`). The
measures work on any `Bed` (die axis x = y = 0, floor z = 0) with each sphere's own radius (the core
region's gaps are in units of the mean radius R):

- `global_relative_density`: N (4/3) pi R^3 / (pi R_D^2 H_bed), H_bed = max z + R;
- `bulk_solid_fraction`: solid volume inside the core region (at least `gap` R from the die wall and the
  floor, and `top_gap` R below H_bed) over the region's volume. Each sphere's share is exact for spheres
  the region cuts by its planes only (spherical segments), and a Gauss-Legendre quadrature over height of
  the exact disc-disc overlap area for spheres the region's cylinder cuts, split where the integrand has
  a kink: within 1e-7 of a sphere's volume for each cut sphere (1e-15 for the closed-form cases);
- `coordination`: geometric contacts, pairs with `|x_i - x_j| <= (R_i + R_j)(1 + tol)`, floor and wall
  separately;
- `check_supports`: every sphere rests on the floor, or gravity lies in the cone of the contact normals of
  the supports it touches (spheres deposited before it, floor, die wall): the check does not trust the
  supports the deposition reports;
- `check_geometry`: largest overlap and die excess.
"""
from __future__ import annotations

import math
import operator
import time

import numpy as np

from .bed import Bed

SUPPORT_FLOOR, SUPPORT_WALL, SUPPORT_NONE = -1, -2, -3   # codes in bed.info["supports"]
# Bump when the C++ deposition changes what it builds for given parameters: it keys the bed cache.
ALGORITHM_VERSION = 1

from .compiled import _compacta, require_engine  # the measures work without the compiled module
from . import validation

_InputError = getattr(_compacta, "InputError", ValueError)


def _integer(name, value, low, high):
    try:
        if isinstance(value, bool):
            raise TypeError
        number = operator.index(value)
    except TypeError:
        raise _InputError(f"deposit: {name} must be an integer, got {value!r}") from None
    if not low <= number <= high:
        rule = f"be at least {low}" if number < low else f"not exceed {high}"
        raise _InputError(f"deposit: {name} must {rule}, got {number}")
    return number


def _length(name, value):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise _InputError(f"deposit: {name} must be a length in metres, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise _InputError(f"deposit: {name} must be positive and finite [m], got {value!r}")
    return number


def default_seed() -> int:
    """The deposition's default seed, BallisticDeposition.Params().seed (written once, in C++)."""
    if _compacta is None:
        require_engine()
    return _compacta.BallisticDeposition.Params().seed


def validate(n, die_diameter, radius, seed=None):
    """The checked parameters (n, die_diameter, radius, seed; seed None: default_seed()); raises
    compacta.InputError (a ValueError)."""
    n = _integer("n (number of spheres)", n, 1, 2**31 - 1)
    die_diameter = _length("die_diameter", die_diameter)
    radius = _length("radius", radius)
    if not radius < die_diameter / 2:
        raise _InputError(f"deposit: radius {radius} m must be smaller than die_diameter/2 = {die_diameter / 2} m")
    seed = _integer("seed", default_seed() if seed is None else seed, 0, 2**64 - 1)
    return n, die_diameter, radius, seed


RADIUS_DISTRIBUTIONS = ("uniform", "normal")
# Largest spread / mean radius that keeps every radius positive: the uniform's half-width is spread sqrt(3);
# the normal is truncated at +-3 of its standard deviations, which is spread / 0.98658 (the truncated
# distribution's own standard deviation is the spread), so it reaches 3.0408 spread.
_HALF_WIDTH = {"uniform": math.sqrt(3.0), "normal": 3.0408125929266}


def validate_spread(radius_spread=0.0, radius_distribution="uniform", radius=None, die_diameter=None):
    """The checked (radius_spread, radius_distribution); raises compacta.InputError naming the problem: a
    spread that is negative, not a number, or so large that the smallest radius would not be positive (or
    the largest would not fit the die), or a distribution other than "uniform" or "normal"."""
    if radius_distribution not in RADIUS_DISTRIBUTIONS:
        raise _InputError(f"deposit: radius_distribution must be one of {', '.join(RADIUS_DISTRIBUTIONS)}, "
                          f"got {radius_distribution!r}")
    try:
        if isinstance(radius_spread, bool):
            raise TypeError
        spread = float(radius_spread)
    except (TypeError, ValueError):
        raise _InputError(f"deposit: radius_spread must be a number (standard deviation / mean radius), "
                          f"got {radius_spread!r}") from None
    if not (math.isfinite(spread) and spread >= 0):
        raise _InputError(f"deposit: radius_spread must be finite and >= 0 (standard deviation / mean radius), "
                          f"got {radius_spread!r}")
    width = _HALF_WIDTH[radius_distribution] * spread
    if not width < 1:
        raise _InputError(f"deposit: radius_spread {spread:g} is too large for the {radius_distribution} "
                          f"distribution: its smallest radius, {1 - width:.4g} R, must stay positive "
                          f"(radius_spread < {1 / _HALF_WIDTH[radius_distribution]:.4g})")
    if radius is not None and die_diameter is not None and not radius * (1 + width) < die_diameter / 2:
        raise _InputError(f"deposit: radius_spread {spread:g} lets the largest radius, {radius * (1 + width):g} m, "
                          f"reach die_diameter/2 = {die_diameter / 2:g} m")
    return spread, radius_distribution


def deposit(n: int, die_diameter: float, radius: float, seed: int | None = None, radius_spread: float = 0.0,
            radius_distribution: str = "uniform") -> Bed:
    """Deposit n spheres of radius `radius` [m] in a die of diameter `die_diameter` [m], seeded (None: the
    default seed of BallisticDeposition.Params).

    radius_spread > 0 (standard deviation / mean radius) draws each sphere's radius from
    radius_distribution: "uniform" on R (1 +- radius_spread sqrt(3)), or "normal" truncated at +-3 of its
    standard deviations and scaled so the truncated distribution's standard deviation is radius_spread R
    (radii within R (1 +- 3.04 radius_spread)); the mean is R either way. Zero spread is the monodisperse
    bed bit for bit. Reproducible bit for bit for a given seed and build. bed.info holds supports (N, 3)
    (sphere index, SUPPORT_FLOOR, SUPPORT_WALL or SUPPORT_NONE padding), support_count, seconds, redraws
    (drops abandoned to round-off and drawn again), segments (rolling stretches), algorithm_version, and for
    a spread, radius_spread and radius_distribution."""
    n, die_diameter, radius, seed = validate(n, die_diameter, radius, seed)
    spread, distribution = validate_spread(radius_spread, radius_distribution, radius, die_diameter)
    # Before the cell grid is allocated; cells are sized by the largest radius.
    validation.memory(n, die_diameter, radius, "deposit: the bed")
    if _compacta is None:
        require_engine()
    params = _compacta.BallisticDeposition.Params()
    params.count, params.die_diameter, params.radius, params.seed = n, die_diameter, radius, seed
    params.radius_spread = spread
    params.radius_distribution = getattr(_compacta.BallisticDeposition.RadiusDistribution, distribution)
    started = time.perf_counter()
    out = _compacta.ballistic_deposition(params)
    seconds = time.perf_counter() - started
    info = dict(supports=np.asarray(out["supports"]), support_count=np.asarray(out["support_count"]),
                seconds=seconds, redraws=int(out["redraws"]), segments=int(out["segments"]),
                max_segments=int(out["max_segments"]), algorithm_version=ALGORITHM_VERSION)
    radii = None
    if spread > 0:
        info.update(radius_spread=spread, radius_distribution=distribution)
        radii = np.asarray(out["radii"])
    return Bed(out["positions"], radius, die_diameter, seed=seed, method="ballistic", info=info, radii=radii)


# ---- measures -------------------------------------------------------------------------------------

def bed_height(bed: Bed) -> float:
    """H_bed = max z + R [m]: where the upper punch starts."""
    return bed.top


def global_relative_density(bed: Bed) -> float:
    """N (4/3) pi R^3 / (pi R_D^2 H_bed)."""
    return bed.relative_density()


def core_region(bed: Bed, gap: float = 4.0, top_gap: float = 4.0):
    """(radius, z_low, z_high) [m] of the bulk region: `gap` R from wall and floor, `top_gap` R below H_bed."""
    r = bed.radius
    region = (bed.die_diameter / 2 - gap * r, gap * r, bed.top - top_gap * r)
    if region[0] <= 0 or region[2] <= region[1]:
        raise ValueError(f"bulk region is empty: die radius {bed.die_diameter / 2} m and bed height {bed.top} m "
                         f"leave no room {gap} R from the wall and floor and {top_gap} R below the top")
    return region


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(48)


def _disc_overlap(a, d, big):
    """Area shared by discs of radii a (small) and `big` whose centres are d apart (arrays)."""
    a = np.maximum(a, 0.0)
    area = np.zeros(a.shape)
    inside = d + a <= big
    area[inside] = np.pi * a[inside] ** 2
    covers = ~inside & (a >= d + big)  # the big disc inside the small one
    area[covers] = np.pi * big * big
    lens = ~inside & ~covers & (d < a + big) & (a > 0)
    if np.any(lens):
        al, dl = a[lens], d[lens]
        c1 = np.clip((dl * dl + al * al - big * big) / (2 * dl * al), -1, 1)
        c2 = np.clip((dl * dl + big * big - al * al) / (2 * dl * big), -1, 1)
        kite = (-dl + al + big) * (dl + al - big) * (dl - al + big) * (dl + al + big)
        area[lens] = al * al * np.arccos(c1) + big * big * np.arccos(c2) - 0.5 * np.sqrt(np.maximum(kite, 0))
    return area


def solid_volume_in_cylinder(centres, radius, cyl_radius, z_low, z_high):
    """Sum over spheres of the volume [m^3] each shares with {r_perp <= cyl_radius, z_low <= z <= z_high}:
    the solid volume there when spheres do not overlap. `radius`: one radius, or one per sphere."""
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    per_sphere = np.ndim(radius) > 0
    if per_sphere:
        radius = np.asarray(radius, dtype=float).reshape(-1)

    def of(mask):  # the radii of the spheres a mask selects
        return radius[mask] if per_sphere else radius

    zc = centres[:, 2]
    d = np.hypot(centres[:, 0], centres[:, 1])
    lo = np.maximum(zc - radius, z_low)
    hi = np.minimum(zc + radius, z_high)
    live = hi > lo
    total = 0.0
    # Spheres inside the cylinder: exact spherical segments between lo and hi.
    plain = live & (d + radius <= cyl_radius)
    t0, t1 = lo[plain] - zc[plain], hi[plain] - zc[plain]
    total += float(np.sum(np.pi * (of(plain)**2 * (t1 - t0) - (t1**3 - t0**3) / 3)))
    cut = live & ~plain & (d < cyl_radius + radius)
    if np.any(cut):
        zc_c, d_c, lo_c, hi_c, r_c = zc[cut], d[cut], lo[cut], hi[cut], of(cut)
        r_col = r_c[:, None] if per_sphere else r_c
        # The disc at height z touches the cylinder from inside or outside where its radius is |R_c - d|.
        tangent = np.abs(cyl_radius - d_c)
        offset = np.sqrt(np.maximum(r_c**2 - tangent**2, 0.0))
        breaks = np.stack([lo_c, np.clip(zc_c - offset, lo_c, hi_c), np.clip(zc_c + offset, lo_c, hi_c), hi_c], axis=1)
        for k in range(3):
            a, b = breaks[:, k], breaks[:, k + 1]
            half = 0.5 * (b - a)
            z = (0.5 * (a + b))[:, None] + half[:, None] * _GAUSS_X[None, :]
            disc = np.sqrt(np.maximum(r_col**2 - (z - zc_c[:, None]) ** 2, 0.0))
            area = _disc_overlap(disc, np.broadcast_to(d_c[:, None], disc.shape), cyl_radius)
            total += float(np.sum(half * (area @ _GAUSS_W)))
    return total


def _radii(bed: Bed):
    """Each sphere's radius for a polydisperse bed, the one radius for a monodisperse one."""
    return bed.radii if bed.polydisperse else bed.radius


def bulk_solid_fraction(bed: Bed, gap: float = 4.0, top_gap: float = 4.0) -> float:
    """Solid fraction of the core region (see core_region): solid volume in it over its volume."""
    cyl, z_low, z_high = core_region(bed, gap, top_gap)
    solid = solid_volume_in_cylinder(bed.positions, _radii(bed), cyl, z_low, z_high)
    return solid / (np.pi * cyl * cyl * (z_high - z_low))


def density_profile(bed: Bed, bins: int = 20, gap: float = 4.0):
    """Solid fraction in horizontal slabs of the core cylinder (r <= R_D - gap R) and of the wall annulus
    outside it, from the floor to H_bed: (slab centres [m], core, annulus)."""
    edges = np.linspace(0.0, bed.top, bins + 1)
    rd = bed.die_diameter / 2
    cyl = rd - gap * bed.radius
    core, ring = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        inner = solid_volume_in_cylinder(bed.positions, _radii(bed), cyl, a, b)
        whole = solid_volume_in_cylinder(bed.positions, _radii(bed), rd, a, b)
        core.append(inner / (np.pi * cyl**2 * (b - a)))
        ring.append((whole - inner) / (np.pi * (rd**2 - cyl**2) * (b - a)))
    return 0.5 * (edges[:-1] + edges[1:]), np.array(core), np.array(ring)


def _pairs(bed: Bed, tol: float = 0.0):
    """Pairs (i, j), i < j, with `|x_i - x_j| <= (R_i + R_j)(1 + tol)`."""
    from scipy.spatial import cKDTree  # heavy: scipy, for this check only
    if bed.n < 2:
        return np.zeros((0, 2), dtype=int)
    if not bed.polydisperse:
        return cKDTree(bed.positions).query_pairs(2 * bed.radius * (1 + tol), output_type="ndarray")
    pairs = cKDTree(bed.positions).query_pairs(2 * bed.radii.max() * (1 + tol), output_type="ndarray")
    if len(pairs) == 0:
        return pairs
    dist = np.linalg.norm(bed.positions[pairs[:, 0]] - bed.positions[pairs[:, 1]], axis=1)
    return pairs[dist <= (bed.radii[pairs[:, 0]] + bed.radii[pairs[:, 1]]) * (1 + tol)]


def _wall_gaps(bed: Bed):
    """Gaps [m] of every sphere to the floor and to the die wall."""
    p = bed.positions
    return p[:, 2] - bed.radii, bed.die_diameter / 2 - bed.radii - np.hypot(p[:, 0], p[:, 1])


def coordination(bed: Bed, tol: float = 1e-6, gap: float = 4.0, top_gap: float = 4.0) -> dict:
    """Geometric coordination: pair contacts `|x_i - x_j| <= (R_i + R_j)(1 + tol)`; floor and wall contacts when
    the gap is <= R_i tol (the mirror convention of SPEC 2 makes a wall gap h count like a pair gap 2h).
    z_mean = 2 pairs / N; z_bulk: mean pair contacts of spheres centred in the core region;
    z_with_walls = (2 pairs + floor + wall) / N."""
    pairs = _pairs(bed, tol)
    per = np.bincount(pairs.ravel(), minlength=bed.n) if bed.n else np.zeros(0, int)
    floor_gap, wall_gap = _wall_gaps(bed)
    floor = int(np.sum(floor_gap <= bed.radii * tol))
    wall = int(np.sum(wall_gap <= bed.radii * tol))
    p = bed.positions
    try:
        cyl, z_low, z_high = core_region(bed, gap, top_gap)
        bulk = (np.hypot(p[:, 0], p[:, 1]) <= cyl) & (p[:, 2] >= z_low) & (p[:, 2] <= z_high)
    except ValueError:  # a bed too small to have a bulk
        bulk = np.zeros(bed.n, dtype=bool)
    n = max(bed.n, 1)
    return dict(pairs=int(len(pairs)), z_mean=2 * len(pairs) / n,
                z_bulk=float(per[bulk].mean()) if bulk.any() else math.nan, n_bulk=int(bulk.sum()),
                floor_contacts=floor, wall_contacts=wall, z_with_walls=(2 * len(pairs) + floor + wall) / n)


def check_geometry(bed: Bed) -> dict:
    """Largest pair overlap (`R_i + R_j - |x_i - x_j|`), die excess (r_perp - (R_D - R_i)) and floor excess
    (R_i - z), all over the (mean) radius R."""
    pairs = _pairs(bed)
    p = bed.positions
    overlap = 0.0
    if len(pairs):
        dist = np.linalg.norm(p[pairs[:, 0]] - p[pairs[:, 1]], axis=1)
        overlap = float(np.max(bed.radii[pairs[:, 0]] + bed.radii[pairs[:, 1]] - dist)) / bed.radius
    floor_gap, wall_gap = _wall_gaps(bed)
    return dict(max_overlap=max(overlap, 0.0), max_die_excess=float(max(-wall_gap.min(), 0.0)) / bed.radius,
                max_floor_excess=float(max(-floor_gap.min(), 0.0)) / bed.radius)


def check_supports(bed: Bed, tol: float = 1e-9) -> dict:
    """Whether every sphere is held: on the floor (gap <= tol R), or gravity is a non-negative combination of
    the normals of what it touches (pair distance <= (R_i + R_j)(1 + tol), wall gap <= tol R) among spheres
    deposited before it (lower index), the floor and the die wall (inward normal). R is the mean radius.
    Returns counts and the indices of spheres that float."""
    from scipy.optimize import nnls  # heavy: scipy, for this check only
    r = bed.radius
    p = bed.positions
    floor_gap, wall_gap = _wall_gaps(bed)
    pairs = _pairs(bed, tol)
    below = [[] for _ in range(bed.n)]
    for i, j in pairs:  # the later sphere rests on the earlier one
        lo, hi = (i, j) if i < j else (j, i)
        below[hi].append(lo)
    on_floor = floor_gap <= tol * r
    floating, counts = [], np.zeros(bed.n, dtype=int)
    worst = 0.0
    for i in np.flatnonzero(~on_floor):
        normals = [(p[i] - p[k]) / np.linalg.norm(p[i] - p[k]) for k in below[i]]
        if wall_gap[i] <= tol * r:
            rho = math.hypot(p[i, 0], p[i, 1])
            normals.append(np.array([-p[i, 0] / rho, -p[i, 1] / rho, 0.0]))
        counts[i] = len(normals)
        if not normals:
            floating.append(int(i))
            continue
        _, residual = nnls(np.array(normals).T, np.array([0.0, 0.0, 1.0]))
        worst = max(worst, residual)
        if residual > 1e-6:
            floating.append(int(i))
    held = ~on_floor
    return dict(on_floor=int(on_floor.sum()), held=int(held.sum()) - len(floating), floating=floating,
                max_residual=worst, touching_supports=np.bincount(counts[held], minlength=4)[:8].tolist())
