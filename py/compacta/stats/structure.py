"""Structure of a packing: bond-orientational order, crystalline particles, layering, g(r).

One entry point for a state (positions from a recording, a periodic cell or a lattice):

    summary(positions, radii=None, walls=None, box=None, bulk=None, contacts=None, ...) -> dict

Definitions (doc/statistics.md, "Structure", gives the same with the defaults):

- Neighbours: either the non-zero contacts (pairs i, j given by the caller, e.g. filtered with SPEC §5's
  eps_tol), or geometric: every pair with `|r_ij| < cutoff (R_i + R_j)` (default cutoff 1.2, between the
  first peak of g(r) at contact and the second shell of a close packing at sqrt(2) d). Periodic cells
  use minimum-image vectors (cKDTree with boxsize).
- Steinhardt, Nelson & Ronchetti, Phys. Rev. B 28, 784 (1983)::

      q_lm(i) = (1/N_b(i)) sum_{j in N(i)} Y_lm(r_ij),   q_l(i) = sqrt(4 pi/(2l+1) sum_m |q_lm(i)|^2),
      w_l(i) = sum_{m1+m2+m3=0} (l l l; m1 m2 m3) q_lm1 q_lm2 q_lm3 / (sum_m |q_lm|^2)^(3/2).

  Perfect lattices (12 nearest neighbours for FCC and HCP): FCC q4 = 0.19094, q6 = 0.57452,
  w6 = -0.01316; HCP q4 = 0.09722, q6 = 0.48476, w6 = -0.01244; BCC with its 8 nearest neighbours
  q4 = 0.50918, q6 = 0.62854, and with the 14 of the first two shells q4 = 0.03637, q6 = 0.51069
  (the values of Mickel et al., J. Chem. Phys. 138, 044501 (2013), Table I; the tests rebuild these
  lattices and check them).
- Lechner & Dellago, J. Chem. Phys. 129, 114707 (2008): the averaged::

      qbar_lm(i) = (1/(N_b(i) + 1)) sum_{k in {i} + N(i)} q_lm(k),

  and qbar_l, wbar_l from qbar_lm as above.
- Solid-like bonds (ten Wolde, Ruiz-Montero & Frenkel, Phys. Rev. Lett. 75, 2714 (1995) and
  J. Chem. Phys. 104, 9932 (1996)): the normalised product::

      d6(i, j) = Re sum_m q_6m(i) q_6m(j)* / (|q_6(i)| |q_6(j)|),   |q_6| = sqrt(sum_m |q_6m|^2),

  is 1 for two identical environments; a bond is solid when d6 > solid_threshold and a particle is
  crystalline with at least min_solid_bonds solid bonds. Defaults 0.7 and 7, thresholds of the kind used
  in the hard-sphere nucleation work that follows ten Wolde et al. (e.g. Auer & Frenkel, Nature 409,
  1020 (2001)); the exact pair differs between papers (7 or 8 bonds; ten Wolde et al.'s Lennard-Jones
  study used a lower d6 threshold) and was not re-checked against the papers here. Both are parameters.
- Lattice type of a crystalline particle: the nearest, in the (qbar4, qbar6) plane, of the perfect FCC,
  HCP and BCC values computed with the same neighbour rule (the plane of Lechner & Dellago's figures;
  BCC has qbar4 near 0.03, HCP near 0.1, FCC near 0.19).

- Axial stacking (axial_stacking): HCP- (eclipsed) or FCC-like (turned by 60 degrees) stacking of the
  layers above and below a particle, for layers stacked along the die axis; on compressed crystals it
  is a better FCC/HCP split than the (qbar4, qbar6) one, whose FCC point the compressed crystals leave.

With contact neighbours a particle needs at least min_solid_bonds contacts to be crystalline: near
jamming (Z near 6) contact neighbours cannot show crystals, which is why the geometric rule is the
default of `summary`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import lpmv

from .coordination import bulk_mask
from . import lattices
from .coordination import nonzero_pairs

DEFAULT_CUTOFF = 1.2
SOLID_THRESHOLD = 0.7
MIN_SOLID_BONDS = 7
LAYERED_TOLERANCE_DEG = 6.0
# polar angles from the die axis of the bonds of close-packed layers stacked along it: in-layer bonds
# (90 degrees) and bonds to the next layer (arccos(sqrt(2/3)) = 35.26 degrees)
LAYERED_ANGLES_DEG = (90.0, float(np.degrees(np.arccos(np.sqrt(2.0 / 3.0)))))


# ---------------------------------------------------------------- Wigner 3j

def wigner_3j(j1: int, j2: int, j3: int, m1: int, m2: int, m3: int) -> float:
    """Wigner 3j symbol for integer arguments, by Racah's formula in exact integer arithmetic."""
    if m1 + m2 + m3 != 0 or abs(m1) > j1 or abs(m2) > j2 or abs(m3) > j3:
        return 0.0
    if j3 < abs(j1 - j2) or j3 > j1 + j2:
        return 0.0
    f = math.factorial
    triangle = f(j1 + j2 - j3) * f(j1 - j2 + j3) * f(-j1 + j2 + j3)
    prefactor_squared = (triangle * f(j1 + m1) * f(j1 - m1) * f(j2 + m2) * f(j2 - m2) * f(j3 + m3) * f(j3 - m3))
    k_min = max(0, j2 - j3 - m1, j1 - j3 + m2)
    k_max = min(j1 + j2 - j3, j1 - m1, j2 + m2)
    total = 0
    for k in range(k_min, k_max + 1):
        denominator = (f(k) * f(j3 - j2 + k + m1) * f(j3 - j1 + k - m2) * f(j1 + j2 - j3 - k)
                       * f(j1 - k - m1) * f(j2 - k + m2))
        total += (-1) ** k * Fraction(1, denominator)
    sign = (-1) ** (j1 - j2 - m3)
    # sqrt(prefactor^2 / (j1+j2+j3+1)!) * sum, kept exact until the last step
    value = total * total * Fraction(prefactor_squared, f(j1 + j2 + j3 + 1))
    return float(sign * math.copysign(math.sqrt(value), float(total)))


@lru_cache(maxsize=None)
def _w_table(l: int):
    """Index arrays (into m = -l..l) and coefficients of the non-zero (l l l; m1 m2 -m1-m2)."""
    a, b, c, coef = [], [], [], []
    for m1 in range(-l, l + 1):
        for m2 in range(-l, l + 1):
            m3 = -m1 - m2
            if abs(m3) <= l:
                w = wigner_3j(l, l, l, m1, m2, m3)
                if w != 0.0:
                    a.append(m1 + l)
                    b.append(m2 + l)
                    c.append(m3 + l)
                    coef.append(w)
    return np.array(a), np.array(b), np.array(c), np.array(coef)


# ---------------------------------------------------------------- neighbours

@dataclass
class Neighbours:
    """Bonds i < j with vectors r_ij = x_j - x_i (minimum image in a periodic box)."""

    n: int                         # number of particles
    i: np.ndarray
    j: np.ndarray
    vectors: np.ndarray            # (n_bonds, 3)
    method: str                    # "contacts" or "cutoff"
    cutoff: float | None = None    # in units of R_i + R_j, for "cutoff"

    @property
    def counts(self) -> np.ndarray:
        return np.bincount(self.i, minlength=self.n) + np.bincount(self.j, minlength=self.n)


def _as_positions(positions) -> np.ndarray:
    positions = np.asarray(positions, float)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions must have shape (N, 3), got {positions.shape}")
    if not np.all(np.isfinite(positions)):
        raise ValueError("positions contain NaN or infinity")
    return positions


def _as_box(box):
    if box is None:
        return None
    box = np.asarray(box, float).reshape(-1)
    if box.size == 1:
        box = np.repeat(box, 3)
    if box.size != 3 or not np.all(box > 0) or not np.all(np.isfinite(box)):
        raise ValueError(f"box must be three positive edge lengths, got {box}")
    return box


def _as_radii(radii, n):
    if radii is None:
        raise ValueError("radii are needed (one per particle, or a single value)")
    radii = np.asarray(radii, float).reshape(-1)
    if radii.size == 1:
        radii = np.full(n, radii[0])
    if radii.size != n:
        raise ValueError(f"radii has {radii.size} entries for {n} particles")
    if not np.all(radii > 0):
        raise ValueError("radii must be positive")
    return radii


def _minimum_image(d, box):
    if box is not None:
        d = d - box * np.round(d / box)
    return d


def cutoff_neighbours(positions, radii, cutoff: float = DEFAULT_CUTOFF, box=None) -> Neighbours:
    """Pairs with `|r_ij| < cutoff (R_i + R_j)`, by cKDTree (periodic with box)."""
    positions = _as_positions(positions)
    n = positions.shape[0]
    radii = _as_radii(radii, n)
    box = _as_box(box)
    if not cutoff > 0:
        raise ValueError(f"cutoff must be positive, got {cutoff}")
    points = np.mod(positions, box) if box is not None else positions
    if box is not None and 2.0 * cutoff * radii.max() > 0.5 * box.min():
        raise ValueError("the neighbour cutoff exceeds half the periodic box: minimum images are ambiguous")
    tree = cKDTree(points, boxsize=box)
    pairs = tree.query_pairs(2.0 * cutoff * radii.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = _minimum_image(points[j] - points[i], box)
    length = np.linalg.norm(d, axis=1)
    keep = length < cutoff * (radii[i] + radii[j])
    return Neighbours(n, i[keep], j[keep], d[keep], "cutoff", cutoff)


def contact_neighbours(positions, i, j, box=None) -> Neighbours:
    """The given pairs (for example the non-zero contacts) as bonds."""
    positions = _as_positions(positions)
    n = positions.shape[0]
    i = np.asarray(i, np.int64).reshape(-1)
    j = np.asarray(j, np.int64).reshape(-1)
    if i.size != j.size:
        raise ValueError("contact index arrays i and j differ in length")
    if i.size and (min(i.min(), j.min()) < 0 or max(i.max(), j.max()) >= n):
        raise ValueError(f"contact indices out of range for {n} particles")
    d = _minimum_image(positions[j] - positions[i], _as_box(box))
    return Neighbours(n, i, j, d, "contacts")


# ---------------------------------------------------------------- bond order

def _harmonics(vectors, l):
    """Y_lm of the bond directions, shape (n_bonds, 2l+1), m = -l..l (scipy's convention, with the
    Condon-Shortley phase: Y_lm = N_lm P_l^m(cos theta) e^{i m phi}).

    Built from the components with elementwise arithmetic and scipy's associated Legendre functions only, so
    the same bonds give the same bits on every call: numpy's arctan2 (what the azimuth would need) takes SIMD or
    scalar paths depending on how its inputs lie in memory, and its results differ in the last bit between
    them."""
    x, y, z = (np.ascontiguousarray(vectors[:, k]) for k in range(3))
    rho2 = x * x + y * y
    r = np.sqrt(rho2 + z * z)
    if np.any(r == 0):
        raise ValueError("two particles at the same position (a zero bond vector)")
    cos_polar = np.clip(z / r, -1.0, 1.0)
    rho = np.sqrt(rho2)
    on_axis = rho == 0  # the azimuth of a bond along z is arbitrary: phi = 0
    c = np.where(on_axis, 1.0, x / np.where(on_axis, 1.0, rho))
    s = np.where(on_axis, 0.0, y / np.where(on_axis, 1.0, rho))
    positive = np.empty((x.size, l + 1), complex)
    cos_m, sin_m = np.ones_like(c), np.zeros_like(s)  # cos(m phi), sin(m phi) by the angle-addition recurrence
    for m in range(l + 1):
        norm = math.sqrt((2 * l + 1) / (4.0 * math.pi) * math.factorial(l - m) / math.factorial(l + m))
        legendre = norm * lpmv(m, l, cos_polar)
        positive[:, m] = legendre * cos_m + 1j * (legendre * sin_m)
        cos_m, sin_m = cos_m * c - sin_m * s, sin_m * c + cos_m * s
    # Y_l,-m = (-1)^m conj(Y_lm) halves the work
    m = np.arange(0, l + 1)
    negative = ((-1.0) ** m[:0:-1])[None, :] * np.conj(positive[:, :0:-1])
    return np.concatenate([negative, positive], axis=1)


def _per_particle_sum(values, index, n):
    """sum of complex rows of values into particles (bincount on the real and imaginary parts)."""
    out = np.empty((n, values.shape[1]), complex)
    for k in range(values.shape[1]):
        out[:, k] = (np.bincount(index, values[:, k].real, minlength=n)
                     + 1j * np.bincount(index, values[:, k].imag, minlength=n))
    return out


def qlm(neighbours: Neighbours, l: int) -> np.ndarray:
    """q_lm(i), shape (n, 2l+1); NaN rows for particles without neighbours."""
    y = _harmonics(neighbours.vectors, l)
    n = neighbours.n
    # the bond seen from j points the other way: Y_lm(-r) = (-1)^l Y_lm(r)
    total = _per_particle_sum(y, neighbours.i, n) + (-1) ** l * _per_particle_sum(y, neighbours.j, n)
    counts = neighbours.counts
    with np.errstate(invalid="ignore", divide="ignore"):
        return total / np.where(counts > 0, counts, np.nan)[:, None]


def averaged_qlm(q: np.ndarray, neighbours: Neighbours) -> np.ndarray:
    """Lechner–Dellago qbar_lm: the mean of q_lm over the particle and its neighbours."""
    n = neighbours.n
    filled = np.nan_to_num(q)
    total = filled + _per_particle_sum(filled[neighbours.j], neighbours.i, n) \
        + _per_particle_sum(filled[neighbours.i], neighbours.j, n)
    counts = neighbours.counts
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts[:, None] > 0, total / (counts + 1)[:, None], np.nan)


def ql(q: np.ndarray) -> np.ndarray:
    l = (q.shape[1] - 1) // 2
    return np.sqrt(4.0 * np.pi / (2 * l + 1) * np.sum(np.abs(q) ** 2, axis=1))


def wl(q: np.ndarray) -> np.ndarray:
    """Normalised third-order invariant w_l (rotation invariant, independent of the 1/N_b scale)."""
    l = (q.shape[1] - 1) // 2
    a, b, c, coef = _w_table(l)
    cubic = np.sum(coef[None, :] * q[:, a] * q[:, b] * q[:, c], axis=1).real
    norm = np.sum(np.abs(q) ** 2, axis=1) ** 1.5
    with np.errstate(invalid="ignore", divide="ignore"):
        return cubic / norm


def bond_order(neighbours: Neighbours) -> dict:
    """Per-particle q4, q6, w6, qbar4, qbar6, wbar6 and the q_6m, qbar_6m vectors (NaN without neighbours)."""
    q4m = qlm(neighbours, 4)
    q6m = qlm(neighbours, 6)
    q4bar_m = averaged_qlm(q4m, neighbours)
    q6bar_m = averaged_qlm(q6m, neighbours)
    return {"q4": ql(q4m), "q6": ql(q6m), "w6": wl(q6m), "q4bar": ql(q4bar_m), "q6bar": ql(q6bar_m),
            "w6bar": wl(q6bar_m), "q6m": q6m, "q6bar_m": q6bar_m}


def solid_bonds(q6m: np.ndarray, neighbours: Neighbours, threshold: float = SOLID_THRESHOLD):
    """d6 of every bond and the number of solid bonds (d6 > threshold) per particle."""
    norm = np.sqrt(np.sum(np.abs(q6m) ** 2, axis=1))
    i, j = neighbours.i, neighbours.j
    with np.errstate(invalid="ignore", divide="ignore"):
        d6 = np.sum(q6m[i] * np.conj(q6m[j]), axis=1).real / (norm[i] * norm[j])
    solid = d6 > threshold
    count = np.bincount(i[solid], minlength=neighbours.n) + np.bincount(j[solid], minlength=neighbours.n)
    return d6, count


def crystalline(q6m, neighbours, threshold: float = SOLID_THRESHOLD, min_bonds: int = MIN_SOLID_BONDS):
    """Mask of crystalline particles (at least min_bonds solid bonds)."""
    _, count = solid_bonds(q6m, neighbours, threshold)
    return count >= min_bonds


@lru_cache(maxsize=None)
def lattice_references() -> dict:
    """(qbar4, qbar6) of perfect FCC, HCP and BCC, neighbours by the default geometric rule (cutoff 1.2:
    12 neighbours for FCC and HCP, 14 for BCC, whose second shell at 1.155 spacings is included)."""
    out = {}
    for name, make in (("fcc", lattices.fcc_lattice), ("hcp", lattices.hcp_lattice), ("bcc", lattices.bcc_lattice)):
        positions, box = make(4, 1.0)
        order = bond_order(cutoff_neighbours(positions, 0.5, DEFAULT_CUTOFF, box))
        out[name] = (float(np.mean(order["q4bar"])), float(np.mean(order["q6bar"])))
    return out


def lattice_type(q4bar, q6bar, is_crystalline) -> np.ndarray:
    """"fcc", "hcp", "bcc" for crystalline particles (nearest reference in the qbar4-qbar6 plane), "" else."""
    refs = lattice_references()
    names = np.array(list(refs))
    points = np.array([refs[k] for k in refs])
    d2 = (np.asarray(q4bar)[:, None] - points[None, :, 0]) ** 2 + (np.asarray(q6bar)[:, None] - points[None, :, 1]) ** 2
    nearest = names[np.argmin(np.nan_to_num(d2, nan=np.inf), axis=1)]
    return np.where(is_crystalline, nearest, "")


def axial_stacking(neighbours: Neighbours, mask, band_deg: float = LAYERED_TOLERANCE_DEG) -> dict:
    """Stacking of close-packed layers along the z axis, seen from each particle of mask.

    A particle's bonds to the layers above and below make polar angles near arccos(sqrt(2/3)) = 35.26
    degrees with the axis (within band_deg). In HCP (ABA) the three bonds up and the three down have the
    same azimuths (eclipsed); in FCC (ABC) they are turned by 60 degrees. For each particle of mask with
    at least 3 bonds up and 3 down, d = median over its up-bonds of the smallest azimuth difference to a
    down-bond: HCP-like when d < 30 degrees, FCC-like otherwise. Returns {n (particles classified),
    hcp_like, fcc_like (shares of them)}. Perfect FCC with (111) along z gives fcc_like 1, HCP hcp_like 1.
    """
    mask = np.asarray(mask, bool)
    v = neighbours.vectors
    cos = np.abs(v[:, 2]) / np.linalg.norm(v, axis=1)
    between = np.abs(np.degrees(np.arccos(np.clip(cos, 0.0, 1.0))) - LAYERED_ANGLES_DEG[1]) < band_deg
    owner = np.concatenate([neighbours.i[between], neighbours.j[between]])
    vectors = np.concatenate([v[between], -v[between]])       # each bond seen from both ends
    keep = mask[owner]
    owner, vectors = owner[keep], vectors[keep]
    order = np.argsort(owner, kind="stable")
    owner, vectors = owner[order], vectors[order]
    azimuth = np.degrees(np.arctan2(vectors[:, 1], vectors[:, 0]))
    up = vectors[:, 2] > 0
    starts = np.searchsorted(owner, np.arange(neighbours.n + 1))
    hcp = fcc = 0
    for p in np.flatnonzero(mask):
        a, b = starts[p], starts[p + 1]
        above, below = azimuth[a:b][up[a:b]], azimuth[a:b][~up[a:b]]
        if above.size >= 3 and below.size >= 3:
            turn = np.abs((above[:, None] - below[None, :] + 180.0) % 360.0 - 180.0).min(axis=1)
            if np.median(turn) < 30.0:
                hcp += 1
            else:
                fcc += 1
    n = hcp + fcc
    return {"n": n, "hcp_like": hcp / n if n else float("nan"), "fcc_like": fcc / n if n else float("nan")}


# ---------------------------------------------------------------- layering

def layered_bond_fraction(vectors, tolerance_deg: float = LAYERED_TOLERANCE_DEG,
                          angles_deg=LAYERED_ANGLES_DEG) -> dict:
    """Fraction of bonds whose polar angle from the die axis (sign-free, 0..90 degrees) lies within
    tolerance of 90 degrees or of 35.26 degrees, and what an isotropic fabric would give."""
    vectors = np.asarray(vectors, float).reshape(-1, 3)
    cos = np.clip(np.abs(vectors[:, 2]) / np.linalg.norm(vectors, axis=1), 0.0, 1.0)
    theta = np.degrees(np.arccos(cos))
    hit = np.zeros(theta.size, bool)
    isotropic = 0.0
    for angle in angles_deg:
        low, high = max(angle - tolerance_deg, 0.0), min(angle + tolerance_deg, 90.0)
        hit |= (theta >= low) & (theta <= high)
        # solid-angle share of the band, for uniformly distributed directions
        isotropic += np.cos(np.radians(low)) - np.cos(np.radians(high))
    return {"fraction": float(hit.mean()) if hit.size else float("nan"), "n_bonds": int(hit.size),
            "n_layered": int(hit.sum()), "isotropic": float(isotropic), "tolerance_deg": tolerance_deg,
            "angles_deg": [float(a) for a in angles_deg]}


def layering_profiles(positions, die_radius: float, lower_z: float, upper_z: float, radius: float,
                      bin_width: float = 0.1, gap_in_radii: float = 4.0) -> dict:
    """Number density of centres against the distance s (in units of radius) from each punch and from
    the die wall, divided by the bed's mean number density N / (pi R_D^2 H).

    The punch profiles reach mid-height and the die-wall profile the axis. Each profile also gets::

        contrast = sqrt( sum_b e_b (n_b/n_mean - 1)^2 / sum_b e_b )   over bins b with s >= gap_in_radii,

    e_b the bin's expected count in a structureless bed (N times its share of the volume): the RMS
    layering away from the first, always sharp, wall layers, each bin weighted by its volume (so the
    small annuli next to the axis do not dominate the die-wall value). Poisson counting noise alone
    gives contrast^2 = (number of bins) / sum_b e_b on average: that is reported as `noise`.
    """
    positions = _as_positions(positions)
    n = positions.shape[0]
    height = upper_z - lower_z
    if not (die_radius > 0 and height > 0 and radius > 0):
        raise ValueError("layering profiles need die_radius > 0, upper_z > lower_z and radius > 0")
    mean_density = n / (np.pi * die_radius ** 2 * height)
    z = positions[:, 2]
    r_perp = np.hypot(positions[:, 0], positions[:, 1])
    out = {"bin_width": bin_width, "units": "particle radius"}
    cases = (("lower_punch", (z - lower_z) / radius, 0.5 * height / radius, None),
             ("upper_punch", (upper_z - z) / radius, 0.5 * height / radius, None),
             ("die_wall", (die_radius - r_perp) / radius, die_radius / radius, "annulus"))
    for name, s, reach, shape in cases:
        edges = np.arange(0.0, reach + bin_width, bin_width)
        edges = edges[edges <= reach + 1e-12]
        counts, _ = np.histogram(s, edges)
        if shape == "annulus":
            outer = die_radius - edges[:-1] * radius
            inner = np.maximum(die_radius - edges[1:] * radius, 0.0)
            volume = np.pi * (outer ** 2 - inner ** 2) * height
        else:
            volume = np.full(counts.size, np.pi * die_radius ** 2 * bin_width * radius)
        expected = mean_density * volume
        profile = counts / expected
        centre = 0.5 * (edges[1:] + edges[:-1])
        far = (centre >= gap_in_radii) & (expected > 0)
        weight = expected[far]
        contrast = np.sqrt(np.sum(weight * (profile[far] - 1.0) ** 2) / weight.sum()) if far.any() else np.nan
        noise = np.sqrt(far.sum() / weight.sum()) if far.any() else np.nan
        out[name] = {"distance": centre, "density": profile, "contrast": float(contrast), "noise": float(noise)}
    return out


# ---------------------------------------------------------------- g(r)

def radial_distribution(positions, first, number_density: float, r_max: float, bin_width: float,
                        box=None) -> dict:
    """g(r) = counts / (N_first n 4 pi r^2 dr), counting every pair with its first particle in `first`
    (a pair of two such particles counts twice, as for a homogeneous system), in the units of
    positions; exact (g -> 1 for an ideal gas) as long as the shells around the first particles stay
    in the region of density `number_density`."""
    positions = _as_positions(positions)
    box = _as_box(box)
    first = np.asarray(first, bool)
    points = np.mod(positions, box) if box is not None else positions
    if box is not None and r_max > 0.5 * box.min():
        raise ValueError("g(r) range exceeds half the periodic box")
    edges = np.arange(0.0, r_max + 0.5 * bin_width, bin_width)
    n_first = int(first.sum())
    if n_first == 0 or not number_density > 0:
        return {"r": 0.5 * (edges[1:] + edges[:-1]), "g": np.full(edges.size - 1, np.nan), "n_first": n_first}
    tree = cKDTree(points, boxsize=box)
    pairs = tree.query_pairs(r_max, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    r = np.linalg.norm(_minimum_image(points[j] - points[i], box), axis=1)
    weight = first[i].astype(float) + first[j]
    counts, _ = np.histogram(r, edges, weights=weight)
    shell = 4.0 / 3.0 * np.pi * (edges[1:] ** 3 - edges[:-1] ** 3)
    return {"r": 0.5 * (edges[1:] + edges[:-1]), "g": counts / (n_first * number_density * shell),
            "n_first": n_first}


# ---------------------------------------------------------------- one state

def _mean(values, mask):
    values = values[mask]
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else float("nan")


def _fraction(mask, within):
    return float(mask[within].mean()) if within.any() else float("nan")


def summary(positions, radii, walls=None, box=None, bulk=None, contacts=None, eps_tol: float | None = None,
            neighbours: str = "cutoff", cutoff: float = DEFAULT_CUTOFF, gap_in_radii: float = 4.0,
            solid_threshold: float = SOLID_THRESHOLD, min_solid_bonds: int = MIN_SOLID_BONDS,
            layered_tolerance_deg: float = LAYERED_TOLERANCE_DEG, profile_bin: float = 0.1,
            gr_max: float = 2.5, gr_bin: float = 0.02, per_particle: bool = False) -> dict:
    """Structure statistics of one state, as a dict of plain numbers (and numpy arrays for profiles).

    Parameters::

      positions   (N, 3) centres.
      radii       (N,) or one value (polydisperse beds: bonds scale with R_i + R_j).
      walls       die geometry {"die_radius", "lower_z", "upper_z"} (the recording's die_radius and punch
                  heights); it defines bulk (coordination.bulk_mask, centre at least gap_in_radii mean
                  radii from every boundary), the layering profiles and the g(r) normalisation.
      box         instead of walls, a triply periodic cell (3 edge lengths, or one): every particle is
                  bulk, neighbours and g(r) use minimum images.
      bulk        optional (N,) mask overriding the bulk region (profiles and g(r) still need walls/box).
      contacts    the contacts: (i, j) index arrays, or a recording's pair dict {"i", "j", "overlap", ...}
                  from which the non-zero ones are kept when eps_tol is given. Used for the layered-bond
                  fraction and for neighbours="contacts".
      neighbours  "cutoff" (pairs closer than cutoff (R_i + R_j)) or "contacts".

    Returns keys::

      neighbours, cutoff, n_particles, n_bulk, mean_neighbours_bulk
      q4_mean, q6_mean, w6_mean, q4bar_mean, q6bar_mean, w6bar_mean       means over bulk particles
      crystalline_fraction_bulk, crystalline_fraction_wall, crystalline_fraction (all particles)
      solid_threshold, min_solid_bonds
      lattice_fraction_bulk {"fcc", "hcp", "bcc"}   shares of the bulk particles (sum = crystalline_fraction_bulk)
      stacking_crystalline_bulk {n, hcp_like, fcc_like}   axial_stacking of the crystalline bulk particles
      q6bar_histogram {"edges", "bulk", "wall"}     counts of qbar6
      layered_bond_fraction, layered_bonds {fraction, n_bonds, n_layered, isotropic, tolerance_deg, angles_deg}
                                                    bulk non-zero contacts (both ends bulk); NaN without contacts
      layering {lower_punch, upper_punch, die_wall: {distance [R], density, contrast, noise}, bin_width}
                                                    with walls only
      g_r {r [mean diameters], g, n_first, density}  pairs with the first particle in bulk, up to gr_max
                                                    diameters (half the box at most)
      per_particle {q4, q6, w6, q4bar, q6bar, w6bar, solid_bonds, crystalline, lattice, bulk} when asked
    """
    positions = _as_positions(positions)
    n = positions.shape[0]
    radii = _as_radii(radii, n)
    box = _as_box(box)
    if walls is not None and box is not None:
        raise ValueError("give walls (a die) or box (a periodic cell), not both")
    if neighbours not in ("cutoff", "contacts"):
        raise ValueError(f"neighbours must be 'cutoff' or 'contacts', got {neighbours!r}")
    radius = float(radii.mean())
    gap = gap_in_radii * radius
    if walls is not None:
        die_radius, lower_z, upper_z = (float(walls[k]) for k in ("die_radius", "lower_z", "upper_z"))
        region = bulk_mask(positions, die_radius, lower_z, upper_z, gap)
    else:
        region = np.ones(n, bool)
    if bulk is not None:
        region = np.asarray(bulk, bool).reshape(-1)
        if region.size != n:
            raise ValueError(f"bulk mask has {region.size} entries for {n} particles")
    wall = ~region

    ci = cj = None
    if contacts is not None:
        if isinstance(contacts, dict):
            ci, cj = np.asarray(contacts["i"], np.int64), np.asarray(contacts["j"], np.int64)
            if eps_tol is not None:
                keep = nonzero_pairs(contacts, radii, eps_tol)
                ci, cj = ci[keep], cj[keep]
        else:
            ci, cj = (np.asarray(a, np.int64).reshape(-1) for a in contacts)
    if neighbours == "contacts":
        if ci is None:
            raise ValueError("neighbours='contacts' needs the contacts")
        bonds = contact_neighbours(positions, ci, cj, box)
    else:
        bonds = cutoff_neighbours(positions, radii, cutoff, box)

    order = bond_order(bonds)
    _, solid_count = solid_bonds(order["q6m"], bonds, solid_threshold)
    is_crystal = solid_count >= min_solid_bonds
    kind = lattice_type(order["q4bar"], order["q6bar"], is_crystal)
    out = {"neighbours": bonds.method, "cutoff": cutoff if bonds.method == "cutoff" else None,
           "n_particles": n, "n_bulk": int(region.sum()),
           "mean_neighbours_bulk": _mean(bonds.counts.astype(float), region)}
    for name in ("q4", "q6", "w6", "q4bar", "q6bar", "w6bar"):
        out[f"{name}_mean"] = _mean(order[name], region)
    out.update(crystalline_fraction_bulk=_fraction(is_crystal, region),
               crystalline_fraction_wall=_fraction(is_crystal, wall),
               crystalline_fraction=float(is_crystal.mean()) if n else float("nan"),
               solid_threshold=solid_threshold, min_solid_bonds=min_solid_bonds,
               lattice_fraction_bulk={k: _fraction(kind == k, region) for k in ("fcc", "hcp", "bcc")})
    out["stacking_crystalline_bulk"] = axial_stacking(bonds, is_crystal & region)
    edges = np.linspace(0.0, 0.7, 36)
    out["q6bar_histogram"] = {"edges": edges,
                              "bulk": np.histogram(order["q6bar"][region & np.isfinite(order["q6bar"])], edges)[0],
                              "wall": np.histogram(order["q6bar"][wall & np.isfinite(order["q6bar"])], edges)[0]}

    if ci is not None:
        both = region[ci] & region[cj]
        vectors = _minimum_image(positions[cj[both]] - positions[ci[both]], box)
        layered = layered_bond_fraction(vectors, layered_tolerance_deg)
        out["layered_bond_fraction"] = layered["fraction"]
        out["layered_bonds"] = layered
    else:
        out["layered_bond_fraction"] = float("nan")

    diameter = 2.0 * radius
    if walls is not None:
        out["layering"] = layering_profiles(positions, die_radius, lower_z, upper_z, radius, profile_bin,
                                            gap_in_radii)
        bulk_volume = np.pi * max(die_radius - gap, 0.0) ** 2 * max(upper_z - lower_z - 2 * gap, 0.0)
        density = region.sum() / bulk_volume if bulk_volume > 0 else float("nan")
        density_name = "bulk: centres in the bulk region / its volume pi (R_D - Gap)^2 (H - 2 Gap)"
    elif box is not None:
        density = n / float(np.prod(box))
        density_name = "periodic cell: N / box volume"
    else:
        density, density_name = float("nan"), "none (no walls or box given)"
    if np.isfinite(density):
        r_max = gr_max * diameter if box is None else min(gr_max * diameter, 0.5 * float(box.min()))
        gr = radial_distribution(positions, region, density, r_max, gr_bin * diameter, box)
        gr["r"] = gr["r"] / diameter
        gr["density"] = density_name
        out["g_r"] = gr

    if per_particle:
        out["per_particle"] = {name: order[name] for name in ("q4", "q6", "w6", "q4bar", "q6bar", "w6bar")}
        out["per_particle"].update(solid_bonds=solid_count, crystalline=is_crystal, lattice=kind, bulk=region)
    return out
