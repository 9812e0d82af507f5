"""Synthetic compacta recordings and samplers with known parameters, for tests.

write_recording() writes exactly the layout of doc/file-format.md (version 1) from plain arrays, so tests
can build hand-made configurations; make_compaction() builds a whole plausible compaction whose
coordination, pressure, force, radius and normal statistics follow known laws.

The samplers are written independently of compacta.stats (their own density formulas), so a test that
fits their samples checks the library rather than repeating it.
"""
from __future__ import annotations

import h5py
import numpy as np

WALLS = ("lower_punch", "upper_punch", "die")
WALL_KINDS = ("plane", "plane", "cylinder")
PAIR_COLUMNS = ("i", "j", "overlap", "force", "contact_radius", "normal")
WALL_COLUMNS = ("particle", "wall", "delta", "overlap", "force", "contact_radius", "normal")
UNITS = {"overlap": "m", "delta": "m", "force": "N", "contact_radius": "m", "normal": "1", "i": "1", "j": "1",
         "particle": "1", "wall": "1"}
OBSERVABLE_UNITS = {"density": "1", "solid_fraction": "1", "punch_gap": "m", "upper_punch_z": "m",
                    "lower_punch_z": "m", "sigma_upper": "Pa", "sigma_lower": "Pa", "die_radial_force": "N",
                    "die_pressure": "Pa", "jammed": "1", "converged": "1", "residual": "1", "mean_force": "N"}


def empty_pairs():
    return {"i": np.zeros(0, np.int32), "j": np.zeros(0, np.int32), "overlap": np.zeros(0),
            "force": np.zeros(0), "contact_radius": np.zeros(0), "normal": np.zeros((0, 3))}


def empty_walls():
    return {"particle": np.zeros(0, np.int32), "wall": np.zeros(0, np.int32), "delta": np.zeros(0),
            "overlap": np.zeros(0), "force": np.zeros(0), "contact_radius": np.zeros(0),
            "normal": np.zeros((0, 3))}


def write_recording(path, radii, records, parameters, omit=()):
    """records: list of dicts with step, positions (N,3), observables {name: float}, pairs, walls (dicts
    of columns as in the format). parameters: /parameters attributes. omit: paths (e.g.
    "observables/density", "contacts/wall") left out, to test error messages."""
    radii = np.asarray(radii, float)
    n_rec = len(records)
    with h5py.File(path, "w") as f:
        h5md = f.create_group("h5md")
        h5md.attrs["version"] = np.array([1, 1])
        h5md.create_group("author").attrs["name"] = "tests"
        creator = h5md.create_group("creator")
        creator.attrs["name"] = "synthetic_recording.py"
        creator.attrs["version"] = "1"
        meta = f.create_group("compacta")
        meta.attrs["format"] = "compacta-recording"
        meta.attrs["format_version"] = 1
        meta.attrs["records"] = n_rec
        params = f.create_group("parameters")
        for key, value in parameters.items():
            params.attrs[key] = value
        params.attrs["fields"] = np.array(["positions", "punch", "solver", "contacts", "walls"],
                                          dtype=h5py.string_dtype())
        params.attrs["n_particles"] = radii.size
        params.create_dataset("wall_names", data=np.array(WALLS, dtype=h5py.string_dtype()))
        params.create_dataset("wall_kinds", data=np.array(WALL_KINDS, dtype=h5py.string_dtype()))
        steps = np.array([r["step"] for r in records], np.int64)
        radius = f.create_dataset("particles/all/radius", data=radii)
        radius.attrs["unit"] = "m"
        if "particles/all/position" not in omit:
            f.create_dataset("particles/all/position/step", data=steps)
            pos = f.create_dataset("particles/all/position/value",
                                   data=np.array([r["positions"] for r in records], float).reshape(n_rec, -1, 3))
            pos.attrs["unit"] = "m"
        names = sorted({name for r in records for name in r["observables"]})
        for name in names:
            if f"observables/{name}" in omit:
                continue
            f.create_dataset(f"observables/{name}/step", data=steps)
            ds = f.create_dataset(f"observables/{name}/value",
                                  data=np.array([r["observables"][name] for r in records], float))
            ds.attrs["unit"] = OBSERVABLE_UNITS.get(name, "1")
        for kind, columns in (("pair", PAIR_COLUMNS), ("wall", WALL_COLUMNS)):
            if f"contacts/{kind}" in omit:
                continue
            key = "pairs" if kind == "pair" else "walls"
            counts = np.array([len(r[key][columns[0]]) for r in records], np.int64)
            starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
            g = f.create_group(f"contacts/{kind}")
            g.create_dataset("step", data=steps)
            g.create_dataset("start", data=starts)
            g.create_dataset("count", data=counts)
            for col in columns:
                parts = [np.asarray(r[key][col]) for r in records]
                dtype = np.int32 if col in ("i", "j", "particle", "wall") else np.float64
                shape = (0, 3) if col == "normal" else (0,)
                data = np.concatenate(parts).astype(dtype) if parts else np.zeros(shape, dtype)
                ds = g.create_dataset(col, data=data.reshape((-1, 3)) if col == "normal" else data)
                ds.attrs["unit"] = UNITS[col]


# ---- samplers (inverse CDF on a fine grid), independent of compacta.stats ----

def sample_power_exp(q, alpha, gamma, lam, c, n, rng, x_max=12.0):
    """Samples of P(x) ~ x^k exp[-(lam |x^q - c|)^alpha], k = q (gamma - 1), by inverse CDF.

    In y = x^(k+1) the density is proportional to exp[-(lam |x^q - c|)^alpha]: bounded even when k < 0,
    so a trapezoidal CDF on a uniform grid in y is accurate."""
    k = q * (gamma - 1.0)
    y = np.linspace(0.0, x_max ** (k + 1.0), 400001)
    x = y ** (1.0 / (k + 1.0))
    g = np.exp(-(lam * np.abs(x ** q - c)) ** alpha)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(y))])
    cdf /= cdf[-1]
    return np.interp(rng.random(n), cdf, y) ** (1.0 / (k + 1.0))


def force_shape(m, contact, alpha, free):
    """(alpha, gamma, lambda, f_0) of the SPEC 5 constrained force forms; free is gamma (pp) or lambda (pw)."""
    s = (2.0 + 1.0 / m) / 3.0
    if contact == "pp":
        return alpha, free, np.sqrt(alpha) - 0.5, np.sqrt(alpha - s)
    return alpha, 2.0 - s, free, alpha - s


def sample_forces(m, contact, alpha, free, n, rng):
    q = 3.0 / (2.0 + 1.0 / m)
    return sample_power_exp(q, *force_shape(m, contact, alpha, free), n, rng)


def sample_radii(alpha, a0, gamma, lam, n, rng):
    return sample_power_exp(3.0, alpha, gamma, lam, a0, n, rng, x_max=4.0)


def sample_normals(a20, a40, a60, n, rng):
    """Unit normals whose |n_z| has density 1 + a20 P2 + a40 P4 + a60 P6 on [0, 1] (rejection sampling),
    random azimuth and random sign."""
    def p(x):
        x2 = x * x
        return (1 + a20 * (3 * x2 - 1) / 2 + a40 * (35 * x2 * x2 - 30 * x2 + 3) / 8
                + a60 * (231 * x2 ** 3 - 315 * x2 * x2 + 105 * x2 - 5) / 16)
    bound = 1 + abs(a20) + abs(a40) + abs(a60)
    out = []
    while sum(len(o) for o in out) < n:
        x = rng.random(2 * n)
        keep = rng.random(2 * n) * bound < p(x)
        out.append(x[keep])
    x = np.concatenate(out)[:n]
    phi = rng.random(n) * 2 * np.pi
    s = np.sqrt(1 - x * x)
    sign = np.where(rng.random(n) < 0.5, -1.0, 1.0)
    return np.column_stack([s * np.cos(phi), s * np.sin(phi), sign * x])


# ---- a whole synthetic compaction ----

TRUTH = dict(rho_c=0.60, Z_c=4.5, Z_0=8.0, theta=0.6, K=4e8, beta=2.2, m=3.0,
             pp=(1.8, 1.6), pw=(1.6, 1.2), radius=(2.0, 1.0, 1.5, 2.0), fabric=(0.3, -0.1, 0.05))


def make_compaction(path, n_records=14, seed=7, truth=TRUTH, law="storakers", die_radii=10.0, height_radii=24.0,
                    unloading_records=0):
    """A die of radius die_radii R (default 10), R = 220 um; N from a loose start at rho = 0.56 in a bed
    height_radii R high (default 24: N = 1935; 22.7 and 30 give a 6k-sized bed); the punch moves down so rho
    runs from 0.56 to 0.85. Contacts join random bulk pairs so that Z follows the jamming law (plus
    sub-threshold contacts that must be ignored); wall contacts go to particles next to the walls.
    unloading_records: records after the densest, rho falling back by 0.002 per record and sigma dropping as an
    elastic unloading would (a springback run); the records before them are the same as without."""
    rng = np.random.default_rng(seed)
    r = 220e-6
    die_radius = die_radii * r
    h0 = height_radii * r
    rho0 = 0.56
    n = int(round(rho0 * die_radius ** 2 * h0 / (4.0 / 3.0 * r ** 3)))
    radii = np.full(n, r)
    # particles uniformly in the cylinder, clear of the walls by R
    rr = (die_radius - r) * np.sqrt(rng.random(n))
    phi = rng.random(n) * 2 * np.pi
    zeta = rng.random(n)                    # fractional height, mapped affinely with the punch
    m = truth["m"]
    records = []
    densities = list(np.linspace(rho0, 0.85, n_records)) + [0.85 - 0.002 * (u + 1) for u in range(unloading_records)]
    for k, rho in enumerate(densities):
        h = n * 4.0 / 3.0 * r ** 3 / (die_radius ** 2 * rho)
        z = r + zeta * (h - 2 * r)
        positions = np.column_stack([rr * np.cos(phi), rr * np.sin(phi), z])
        loaded = rho > truth["rho_c"]
        pairs, walls = empty_pairs(), empty_walls()
        if loaded:
            bulk = np.flatnonzero((die_radius - rr >= 4 * r) & (z >= 4 * r) & (h - z >= 4 * r))
            z_target = truth["Z_c"] + truth["Z_0"] * (rho - truth["rho_c"]) ** truth["theta"]
            n_pairs = int(round(z_target * n / 2))
            # pairs among all particles: bulk Z is then the target on average
            i = rng.integers(0, n, n_pairs)
            j = (i + rng.integers(1, n, n_pairs)) % n
            i, j = np.minimum(i, j), np.maximum(i, j)
            f_av = 1e-3 * (rho - truth["rho_c"]) ** 1.5
            forces = f_av * sample_forces(m, "pp", *truth["pp"], n_pairs, rng)
            a = 0.05 * r * sample_radii(*truth["radius"], n_pairs, rng)
            n_sub = n // 10                  # contacts below eps_tol: must not count
            si = rng.integers(0, n - 1, n_sub)
            pairs = {"i": np.concatenate([i, si]), "j": np.concatenate([j, si + 1]),
                     "overlap": np.concatenate([2 * r * rng.uniform(1e-4, 1e-2, n_pairs),
                                                2 * r * rng.uniform(1e-7, 4e-5, n_sub)]),
                     "force": np.concatenate([forces, np.full(n_sub, 1e-12)]),
                     "contact_radius": np.concatenate([a, np.full(n_sub, 1e-3 * r)]),
                     "normal": np.concatenate([sample_normals(*truth["fabric"], n_pairs, rng),
                                               np.tile([0.0, 0.0, 1.0], (n_sub, 1))])}
            near = np.setdiff1d(np.arange(n), bulk)
            wp = rng.choice(near, size=min(near.size, n // 4), replace=False)
            nw = wp.size
            wall = np.where(z[wp] < h / 2, 0, 1)
            wall[die_radius - rr[wp] < 2 * r] = 2
            delta = r * rng.uniform(1e-4, 1e-2, nw)
            walls = {"particle": wp, "wall": wall, "delta": delta, "overlap": 2 * delta,
                     "force": f_av * sample_forces(m, "pw", *truth["pw"], nw, rng),
                     "contact_radius": 0.05 * r * sample_radii(*truth["radius"], nw, rng),
                     "normal": np.tile([0.0, 0.0, 1.0], (nw, 1))}
        sigma = truth["K"] * (rho - truth["rho_c"]) ** truth["beta"] * np.exp(rng.normal(0, 0.03)) \
            if loaded else 0.0
        if k >= n_records:      # unloading: sigma falls by a decade per 0.002 of density
            sigma = truth["K"] * (0.85 - truth["rho_c"]) ** truth["beta"] * 10.0 ** (-(k - n_records + 1))
        observables = {"density": rho, "solid_fraction": rho, "punch_gap": h, "upper_punch_z": h,
                       "lower_punch_z": 0.0, "sigma_upper": sigma, "sigma_lower": 0.9 * sigma,
                       "die_pressure": 0.4 * sigma, "die_radial_force": 0.4 * sigma * 2 * np.pi * die_radius * h,
                       "jammed": float(loaded), "converged": 1.0, "residual": 1e-9,
                       "mean_force": float(pairs["force"].mean()) if loaded else 0.0}
        records.append({"step": 10 * k, "positions": positions, "observables": observables,
                        "pairs": pairs, "walls": walls})
    parameters = {"law": law, "die_wall": "flat", "die_radius": die_radius, "increment": 1e-6, "seed": seed}
    if law == "storakers":
        parameters.update(kappa=245e9, m=m)
    else:
        parameters.update(youngs_modulus=210e9, poisson_ratio=0.3)
    write_recording(path, radii, records, parameters)
    return path
