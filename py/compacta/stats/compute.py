"""Compute objects in freud's style for the per-state statistics: configure, `compute(...)`, read the results::

    import compacta
    from compacta import stats
    state = compacta.open("run.h5")[-1]                     # a compacta.inspection.State
    z = stats.Coordination().compute(state).z_non_rattlers
    fabric = stats.Fabric(bins=18, strong=True).compute(state)
    fabric.projection["force"]["a20"].value                   # an Estimate: value and ci95
    stats.ForceDistribution(m=5.0, contact="pp").compute(state).fit.parameters

Each object takes its settings when it is made; `compute` takes a State (a record `rec[k]` or a live scene's
`compacta.inspection.state_of_scene`) or the same arrays by keyword (StateCompute.compute), returns the object,
and its results are read-only attributes afterwards (reading one before compute raises RuntimeError).

They call the functions of coordination.py, fabric.py, structure.py, distributions.py and radius_limit.py with the
selections `compacta analyze` makes (compacta.analysis): non-zero contacts by eps_tol, bulk particles at least gap
from every wall, the contact sets pp (bulk pairs), pp_near_wall and pw. So on a recorded state they give what the
analysis reports for it, bit for bit. eps_tol and gap_in_radii left at None take a State's own (its `eps_tol`,
`gap`), or the defaults of `compacta analyze` for arrays.

stats sits below inspection in the package's floors (doc/architecture.md): a State is read by its
attributes (positions, radii, pair_table, wall_table, die_radius, lower_z, upper_z, eps_tol, gap), never
imported.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import validation
from . import coordination, distributions, fabric, radius_limit, structure
from .lsq import FitError

from .coordination import DEFAULT_EPS_TOL, DEFAULT_GAP_IN_RADII  # noqa: F401 (re-exported: the criteria's defaults)
CONTACT_SETS = ("pp", "pp_near_wall", "pw")          # the regions of compacta analyze's distributions
FABRIC_REGIONS = ("bulk", "near_wall", "all")
STATE_ATTRIBUTES = ("positions", "radii", "pair_table", "wall_table", "die_radius", "lower_z", "upper_z",
                    "eps_tol", "gap")
INDEX_COLUMNS = ("i", "j", "particle")


@dataclass(frozen=True)
class _Bed:
    """The checked inputs of one compute: arrays, die, and the criteria they are judged by."""

    positions: np.ndarray
    radii: np.ndarray
    pairs: dict | None
    walls: dict | None
    die_radius: float
    lower_z: float
    upper_z: float
    eps_tol: float
    gap: float                # absolute, gap_in_radii times the mean radius
    gap_in_radii: float

    @property
    def walls_json(self) -> dict:
        """The die as structure.summary and compacta.analysis take it."""
        return {"die_radius": self.die_radius, "lower_z": self.lower_z, "upper_z": self.upper_z}

    def bulk(self) -> np.ndarray:
        return coordination.bulk_mask(self.positions, self.die_radius, self.lower_z, self.upper_z, self.gap)

    def nonzero_pairs(self) -> np.ndarray:
        return coordination.nonzero_pairs(self.pairs, self.radii, self.eps_tol)

    def nonzero_walls(self) -> np.ndarray:
        return coordination.nonzero_walls(self.walls, self.radii, self.eps_tol)

    def pair_sets(self) -> dict:
        """Masks over the pair contacts: pp (non-zero, both particles bulk), pp_near_wall (the other non-zero
        ones) and all (every non-zero one), as compacta.analysis splits them."""
        nonzero = self.nonzero_pairs()
        bulk = self.bulk()
        both_bulk = nonzero & bulk[self.pairs["i"]] & bulk[self.pairs["j"]]
        return {"pp": both_bulk, "pp_near_wall": nonzero & ~both_bulk, "all": nonzero}


def _table(what: str, name: str, table, columns, n: int) -> dict:
    """The columns of a contact table as numpy arrays, checked: present, of one length, indices in range."""
    if not hasattr(table, "keys"):
        raise ValueError(f"{what}: {name} must be a dict of columns ({', '.join(columns)}), got "
                         f"{type(table).__name__}")
    missing = [c for c in columns if c not in table]
    if missing:
        raise ValueError(f"{what}: {name} lacks the column(s) {', '.join(missing)}")
    out = {c: np.asarray(table[c]) for c in columns}
    lengths = {c: out[c].shape[0] if out[c].ndim else -1 for c in columns}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"{what}: the columns of {name} differ in length ({lengths})")
    for c in columns:
        column = out[c]
        if c in INDEX_COLUMNS:
            if column.size and column.dtype.kind not in "iu":
                raise ValueError(f"{what}: {name}[{c!r}] must hold integer particle indices, got {column.dtype}")
            column = column.astype(np.int64)
            if column.size and (column.min() < 0 or column.max() >= n):
                raise ValueError(f"{what}: {name}[{c!r}] holds particle indices outside 0..{n - 1}")
        else:
            column = column.astype(float)
            if c == "normal" and column.size and column.shape[1:] != (3,):
                raise ValueError(f"{what}: {name}['normal'] must have shape (n, 3), got {column.shape}")
            if not np.all(np.isfinite(column)):
                raise ValueError(f"{what}: {name}[{c!r}] holds NaN or infinity")
        out[c] = column.reshape(-1, 3) if c == "normal" else column
    return out


def _bed(what: str, state, arrays: dict, eps_tol, gap_in_radii, pair_columns, wall_columns) -> _Bed:
    """A State's arrays or the keyword ones, checked; eps_tol and gap_in_radii None take the State's."""
    given = sorted(k for k, v in arrays.items() if v is not None)
    if state is not None:
        if given:
            raise ValueError(f"{what}: give a State or arrays ({', '.join(given)}), not both")
        lacking = [a for a in STATE_ATTRIBUTES if not hasattr(state, a)]
        if lacking:
            raise TypeError(f"{what} takes a compacta.inspection.State (e.g. compacta.open(path)[k]) or keyword "
                            f"arrays; a {type(state).__name__} has no {', '.join(lacking)}")
        arrays = {"positions": state.positions, "radii": state.radii, "pairs": state.pair_table,
                  "walls": state.wall_table, "die_radius": state.die_radius, "lower_z": state.lower_z,
                  "upper_z": state.upper_z}
    needed = ["positions", "radii", "die_radius", "lower_z", "upper_z"] + (["pairs"] if pair_columns else []) \
        + (["walls"] if wall_columns else [])
    missing = [k for k in needed if arrays.get(k) is None]
    if missing:
        raise ValueError(f"{what} needs a State or the arrays {', '.join(needed)}: {', '.join(missing)} missing")
    positions = np.asarray(arrays["positions"], float)
    if positions.ndim != 2 or positions.shape[1] != 3 or positions.shape[0] == 0:
        raise ValueError(f"{what}: positions must have shape (N, 3) with N >= 1, got {positions.shape}")
    if not np.all(np.isfinite(positions)):
        raise ValueError(f"{what}: positions hold NaN or infinity")
    radii = np.asarray(arrays["radii"], float).reshape(-1)
    if radii.size != positions.shape[0]:
        raise ValueError(f"{what}: {positions.shape[0]} positions but {radii.size} radii")
    if not (np.all(np.isfinite(radii)) and np.all(radii > 0)):
        raise ValueError(f"{what}: radii must be positive and finite")
    n = radii.size
    pairs = _table(what, "pairs", arrays["pairs"], pair_columns, n) if pair_columns else None
    walls = _table(what, "walls", arrays["walls"], wall_columns, n) if wall_columns else None
    die_radius = validation.finite(f"{what}: die_radius", arrays["die_radius"], 0.0, None, low_open=False)
    lower_z = validation.finite(f"{what}: lower_z", arrays["lower_z"])
    upper_z = validation.finite(f"{what}: upper_z", arrays["upper_z"], lower_z, None)
    radius = float(radii.mean())
    if eps_tol is None:
        eps_tol = state.eps_tol if state is not None else DEFAULT_EPS_TOL
    if gap_in_radii is not None:
        gap = gap_in_radii * radius                 # the product compacta.analysis and a State form
    elif state is not None:
        gap = float(state.gap)
        gap_in_radii = gap / radius
    else:
        gap_in_radii = DEFAULT_GAP_IN_RADII
        gap = gap_in_radii * radius
    return _Bed(positions, radii, pairs, walls, die_radius, lower_z, upper_z, float(eps_tol), float(gap),
                float(gap_in_radii))


def _check_criteria(eps_tol, gap_in_radii):
    """The settings of compacta analyze's criteria, checked as analyze checks them; None is left for later."""
    if eps_tol is not None:
        validation.finite("eps_tol", eps_tol, 0.0, 0.5, low_open=False)
    if gap_in_radii is not None:
        validation.finite("gap_in_radii", gap_in_radii, 0.0, 1e4, low_open=False)
    return eps_tol, gap_in_radii


def _read_only(value):
    """A view of an array that cannot be written through (the results are read-only); other values as given."""
    if isinstance(value, np.ndarray):
        value = value.view()
        value.flags.writeable = False
    return value


class _Result(property):
    """A read-only result attribute, named by the class attribute it is assigned to: its value after compute,
    RuntimeError before. A property, so help() and the API reference show it with its doc."""

    def __init__(self, doc: str):
        super().__init__(self._read, doc=doc)
        self.name = ""

    def __set_name__(self, owner, name):
        self.name = name

    def _read(self, instance):
        return instance._value(self.name)


class StateCompute:
    """What every compute object of this module shares: `compute` on a State or on keyword arrays, results
    that exist only after it. A subclass names the contact columns it reads (`_pair_columns`,
    `_wall_columns`) and computes from the checked inputs in `_compute`."""

    _pair_columns: tuple = ()
    _wall_columns: tuple = ()
    eps_tol = None
    gap_in_radii = None

    def compute(self, state=None, *, positions=None, radii=None, pairs=None, walls=None, die_radius=None,
                lower_z=None, upper_z=None):
        """Compute from a State, or from its arrays by keyword; returns self.

        Keyword form::

          positions    (N, 3) centres [m]
          radii        (N,) radii [m]
          pairs        the pair contacts: a dict of columns as a recording holds them ("i", "j", "overlap",
                       and "force", "normal", "contact_radius" where the statistic reads them)
          walls        the wall contacts: "particle", "overlap" (gamma_w = 2 delta), "force", "contact_radius"
          die_radius   the die's radius (0: no die, nothing to keep away from radially)
          lower_z      the lower punch's height
          upper_z      the upper punch's height

        Which of pairs and walls a statistic needs its class says; the others may be left out. Besides its
        statistics every object then has `criteria`: the eps_tol, gap [m] and gap_in_radii it used."""
        self._results = None        # a failed compute leaves no results of an earlier one behind
        bed = _bed(f"{type(self).__name__}.compute", state,
                   {"positions": positions, "radii": radii, "pairs": pairs, "walls": walls,
                    "die_radius": die_radius, "lower_z": lower_z, "upper_z": upper_z},
                   self.eps_tol, self.gap_in_radii, self._pair_columns, self._wall_columns)
        results = self._compute(bed)
        results["criteria"] = {"eps_tol": bed.eps_tol, "gap": bed.gap, "gap_in_radii": bed.gap_in_radii}
        self._results = {name: _read_only(value) for name, value in results.items()}
        return self

    def _compute(self, bed: _Bed) -> dict:
        raise NotImplementedError

    def _value(self, name: str):
        results = getattr(self, "_results", None)
        if results is None:
            raise RuntimeError(f"{type(self).__name__}: call compute(...) first ({name} is one of its results)")
        return results[name]

    criteria = _Result("The criteria the last compute used: eps_tol, gap [m] and gap_in_radii (the "
                       "settings, or the State's where they were None).")

    @property
    def computed(self) -> bool:
        """Whether the results of a compute are there to read."""
        return getattr(self, "_results", None) is not None


class Coordination(StateCompute):
    """Coordination of a state (coordination.py, SPEC section 5): non-zero contacts, bulk, rattlers.

    Settings: eps_tol (a contact is non-zero when gamma / (R_i + R_j) > eps_tol, a wall contact when
    gamma_w / (2 R_i) > eps_tol) and gap_in_radii (bulk: centre at least gap_in_radii mean radii from the die
    wall and both punches); None takes the State's own, or 5e-5 and 4 for arrays. Reads pairs ("i", "j",
    "overlap") and walls ("particle", "overlap").

    Results, as `compacta analyze` reports them per record: z (mean non-zero contacts of a bulk particle,
    NaN without bulk particles), z_non_rattlers (mean over bulk non-rattlers of their contacts with
    non-rattlers and walls), n_bulk, n_bulk_non_rattlers, n_rattlers (over the whole bed), n_pp_nonzero,
    n_pw_nonzero; per particle: contacts (non-zero contacts, pairs and walls), contacts_non_rattlers (in
    the network left after rattler removal; a rattler's own count there is where its removal left it),
    bulk and rattlers (masks); per contact: nonzero_pairs, nonzero_walls (masks); and criteria (as every
    compute object)."""

    _pair_columns = ("i", "j", "overlap")
    _wall_columns = ("particle", "overlap")

    def __init__(self, eps_tol: float | None = None, gap_in_radii: float | None = None):
        self.eps_tol, self.gap_in_radii = _check_criteria(eps_tol, gap_in_radii)

    def _compute(self, bed):
        row = coordination.coordination(bed.positions, bed.radii, bed.pairs, bed.walls, bed.die_radius,
                                        bed.lower_z, bed.upper_z, bed.eps_tol, bed.gap)
        pp, pw = bed.nonzero_pairs(), bed.nonzero_walls()
        i, j, wall_particle = bed.pairs["i"][pp], bed.pairs["j"][pp], bed.walls["particle"][pw]
        n = bed.radii.size
        active, active_counts = coordination.non_rattlers(n, i, j, wall_particle)
        return {"z": row.z, "z_non_rattlers": row.z_non_rattlers, "n_bulk": row.n_bulk,
                "n_bulk_non_rattlers": row.n_bulk_non_rattlers, "n_rattlers": row.n_rattlers,
                "n_pp_nonzero": row.n_pp_nonzero, "n_pw_nonzero": row.n_pw_nonzero,
                "contacts": coordination.contact_counts(n, i, j, wall_particle),
                "contacts_non_rattlers": active_counts, "bulk": bed.bulk(), "rattlers": ~active,
                "nonzero_pairs": pp, "nonzero_walls": pw}

    z = _Result("Mean number of non-zero contacts (pairs and walls) of a bulk particle; NaN without bulk.")
    z_non_rattlers = _Result("Mean over bulk non-rattlers of their non-zero contacts with "
                             "non-rattlers and walls; NaN without any.")
    n_bulk = _Result("Number of bulk particles.")
    n_bulk_non_rattlers = _Result("Number of bulk particles that are not rattlers.")
    n_rattlers = _Result("Rattlers over the whole bed (fewer than 4 non-zero contacts, removed "
                         "iteratively).")
    n_pp_nonzero = _Result("Non-zero pair contacts in the whole bed.")
    n_pw_nonzero = _Result("Non-zero wall contacts in the whole bed.")
    contacts = _Result("Non-zero contacts of each particle, pairs and walls (N,).")
    contacts_non_rattlers = _Result("Each particle's non-zero contacts with non-rattlers "
                                    "and walls once the rattlers are removed (N,).")
    bulk = _Result("Mask of the bulk particles (N,).")
    rattlers = _Result("Mask of the rattlers (N,).")
    nonzero_pairs = _Result("Mask of the non-zero pair contacts.")
    nonzero_walls = _Result("Mask of the non-zero wall contacts.")


class Fabric(StateCompute):
    """Fabric of the non-zero pair contacts of a region (fabric.py, SPEC section 5): the projection and the
    least-squares fits of `p(x) = 1 + a20 P2(x) + a40 P4(x) + a60 P6(x)`, `x = |n_z|`, count- and force-weighted.

    Settings: bins (of the histogram the fits see, 18 as in `compacta analyze`), strong (only the contacts
    whose force exceeds the mean force of the region's non-zero pair contacts), region ("bulk": both
    particles in the bulk, the fabric `compacta analyze` reports; "near_wall": the other non-zero pair
    contacts, its near_wall entry; "all": every non-zero pair contact), eps_tol and gap_in_radii as in
    Coordination. Reads pairs ("i", "j", "overlap", "force", "normal").

    Results: summary (fabric.fabric_summary of the region: its "all" and "strong" subsets, each count- and
    force-weighted, as `compacta analyze` reports it), and of the chosen subset: n (contacts), normals,
    forces, axial_cosine (x), projection (`{"count"|"force": {"a20", "a40", "a60": Estimate}}`) and fit
    (`{"count"|"force": {"order1", "order2", "order3": {coefficients, chi2, dof, p_value}}}`). compute raises
    FitError when the subset has fewer than 2 bins contacts."""

    _pair_columns = ("i", "j", "overlap", "force", "normal")

    def __init__(self, bins: int = 18, strong: bool = False, region: str = "bulk", eps_tol: float | None = None,
                 gap_in_radii: float | None = None):
        self.bins = validation.integer("bins", bins, 4, 10_000)
        if not isinstance(strong, (bool, np.bool_)):
            raise ValueError(f"strong must be True or False, got {strong!r}")
        if region not in FABRIC_REGIONS:
            raise ValueError(f"region must be one of {', '.join(FABRIC_REGIONS)}, got {region!r}")
        self.strong, self.region = bool(strong), region
        self.eps_tol, self.gap_in_radii = _check_criteria(eps_tol, gap_in_radii)

    def _compute(self, bed):
        mask = bed.pair_sets()[{"bulk": "pp", "near_wall": "pp_near_wall", "all": "all"}[self.region]]
        normals, forces = bed.pairs["normal"][mask], bed.pairs["force"][mask]
        summary = fabric.fabric_summary(normals, forces, self.bins)
        subset = "strong" if self.strong else "all"
        if "error" in summary[subset]["count"]:
            raise FitError(f"Fabric ({self.region} region, {subset} contacts): {summary[subset]['count']['error']}")
        if self.strong:
            # fabric_summary's strong subset: force above the mean of the region's contacts
            keep = forces > forces.mean()
            normals, forces = normals[keep], forces[keep]
        weighted = {w: summary[subset][w] for w in ("count", "force")}
        return {"summary": summary, "n": weighted["count"]["n"], "normals": normals, "forces": forces,
                "axial_cosine": fabric.axial_cosine(normals),
                "projection": {w: entry["projection"] for w, entry in weighted.items()},
                "fit": {w: entry["fit"] for w, entry in weighted.items()}}

    summary = _Result("fabric.fabric_summary of the region's non-zero pair contacts (all and strong).")
    n = _Result("Number of contacts in the chosen subset.")
    normals = _Result("Unit normals of the chosen contacts (n, 3).")
    forces = _Result("Forces of the chosen contacts [N].")
    axial_cosine = _Result("`x = |n_z|` of the chosen contacts.")
    projection = _Result("`{'count'|'force': {'a20', 'a40', 'a60': Estimate}}` by projection.")
    fit = _Result("`{'count'|'force': {'order1', 'order2', 'order3': fit}}` by least squares "
                  "(fabric.fit_expansion).")


class Structure(StateCompute):
    """Bond-orientational order and crystalline particles of a state (structure.summary, doc/statistics.md
    "Structure"), with the neighbours and bulk of `compacta analyze`.

    Settings: neighbours ("cutoff": pairs closer than cutoff (R_i + R_j); "contacts": the non-zero pair
    contacts), cutoff (1.2), solid_threshold (d6 of a solid bond, 0.7), min_solid_bonds (of a crystalline
    particle, 7), eps_tol and gap_in_radii as in Coordination. Reads pairs ("i", "j", "overlap": the
    non-zero ones give the layered bonds, and the neighbours with neighbours="contacts").

    Results: per particle q4, q6, w6, q4bar, q6bar, w6bar (Steinhardt and Lechner-Dellago; NaN without
    neighbours), solid_bonds, crystalline (mask), lattice ("fcc", "hcp", "bcc" for a crystalline particle,
    "" else), bulk (mask); crystalline_fraction, crystalline_fraction_bulk, crystalline_fraction_wall; and
    summary, the dict `compacta analyze` reports (structure.summary: means, fractions, stacking, layered
    bonds, layering profiles, g(r))."""

    _pair_columns = ("i", "j", "overlap")

    def __init__(self, neighbours: str = "cutoff", cutoff: float = structure.DEFAULT_CUTOFF,
                 solid_threshold: float = structure.SOLID_THRESHOLD, min_solid_bonds: int = structure.MIN_SOLID_BONDS,
                 eps_tol: float | None = None, gap_in_radii: float | None = None):
        if neighbours not in ("cutoff", "contacts"):
            raise ValueError(f"neighbours must be 'cutoff' or 'contacts', got {neighbours!r}")
        self.neighbours = neighbours
        self.cutoff = validation.finite("cutoff", cutoff, 0.0, validation.MAX_CUTOFF, high_open=False)
        self.solid_threshold = validation.finite("solid_threshold", solid_threshold, -1.0, 1.0, low_open=False,
                                                 high_open=False)
        self.min_solid_bonds = validation.integer("min_solid_bonds", min_solid_bonds, 1)
        self.eps_tol, self.gap_in_radii = _check_criteria(eps_tol, gap_in_radii)

    def _compute(self, bed):
        summary = structure.summary(bed.positions, bed.radii, walls=bed.walls_json, bulk=bed.bulk(),
                                    contacts=bed.pairs, eps_tol=bed.eps_tol, neighbours=self.neighbours,
                                    cutoff=self.cutoff, gap_in_radii=bed.gap_in_radii,
                                    solid_threshold=self.solid_threshold, min_solid_bonds=self.min_solid_bonds,
                                    per_particle=True)
        per_particle = summary.pop("per_particle")
        fractions = {name: summary[name] for name in ("crystalline_fraction", "crystalline_fraction_bulk",
                                                      "crystalline_fraction_wall")}
        return {**per_particle, **fractions, "summary": summary}

    q4 = _Result("Steinhardt q4 of each particle (N,).")
    q6 = _Result("Steinhardt q6 of each particle (N,).")
    w6 = _Result("Normalised third-order invariant w6 of each particle (N,).")
    q4bar = _Result("Lechner-Dellago averaged q4 (N,).")
    q6bar = _Result("Lechner-Dellago averaged q6 (N,).")
    w6bar = _Result("Lechner-Dellago averaged w6 (N,).")
    solid_bonds = _Result("Number of solid bonds (d6 > solid_threshold) of each particle (N,).")
    crystalline = _Result("Mask of the crystalline particles (at least min_solid_bonds solid bonds).")
    lattice = _Result("'fcc', 'hcp' or 'bcc' for a crystalline particle (nearest in the qbar4-qbar6 "
                      "plane), '' else.")
    bulk = _Result("Mask of the bulk particles (N,).")
    crystalline_fraction = _Result("Crystalline share of all particles.")
    crystalline_fraction_bulk = _Result("Crystalline share of the bulk particles.")
    crystalline_fraction_wall = _Result("Crystalline share of the near-wall particles.")
    summary = _Result("structure.summary of the state, as `compacta analyze` reports it.")


class _ContactDistribution(StateCompute):
    """A distribution fitted to one contact set of compacta analyze: pp (non-zero pair contacts with both
    particles in the bulk), pp_near_wall (the other non-zero pair contacts) or pw (non-zero wall contacts)."""

    _column = ""          # the recorded column fitted: "force" or "contact_radius"

    def __init__(self, contact: str, eps_tol, gap_in_radii):
        if contact not in CONTACT_SETS:
            raise ValueError(f"contact must be one of {', '.join(CONTACT_SETS)}, got {contact!r}")
        self.contact = contact
        self.eps_tol, self.gap_in_radii = _check_criteria(eps_tol, gap_in_radii)
        # pp sets read the pairs and the bulk; pw reads the walls only
        columns = ("i", "j", "overlap", self._column)
        self._pair_columns = columns if contact != "pw" else ()
        self._wall_columns = ("particle", "overlap", self._column) if contact == "pw" else ()

    def _values(self, bed) -> np.ndarray:
        """The fitted column of the contact set."""
        if self.contact == "pw":
            return bed.walls[self._column][bed.nonzero_walls()]
        return bed.pairs[self._column][bed.pair_sets()[self.contact]]


def _normalised(values: np.ndarray) -> np.ndarray:
    """values over their mean, as compacta.analysis draws them (empty stays empty)."""
    return values / values.mean() if values.size else values


class ForceDistribution(_ContactDistribution):
    """The contact-force distribution of one contact set, fitted by maximum likelihood (distributions.py,
    SPEC section 5): `P(f/f_av) ~ x^(q(gamma-1)) exp[-(lambda |x^q - f_0|)^alpha]`, q = 3/(2 + 1/m).

    Settings: m (the hardening exponent of the law, F ~ a^(2 + 1/m): Storakers' m, 1 for Hertz, inf for Hooke;
    compacta.analysis.hardening_exponent reads it from a recording's parameters), contact ("pp": non-zero pair
    contacts with both particles in the bulk; "pp_near_wall": the other non-zero pair contacts; "pw": the
    non-zero wall contacts, with the wall form), eps_tol and gap_in_radii as in Coordination.

    Results: fit (distributions.DistributionFit: parameters, derived, ks_p_value, to_json(), pdf, cdf), forces
    (the fitted forces [N]) and samples (f / f_av). compute raises FitError with fewer than 50 contacts."""

    _column = "force"

    def __init__(self, m: float, contact: str = "pp", eps_tol: float | None = None,
                 gap_in_radii: float | None = None):
        try:
            self.m = float(m)
        except (TypeError, ValueError):
            raise ValueError(f"m must be a number, got {m!r}") from None
        if not self.m > 0:          # inf is a law with F ~ a^2 (Hooke): q = 3/2
            raise ValueError(f"m must be > 0 (inf for F ~ a^2), got {m!r}")
        super().__init__(contact, eps_tol, gap_in_radii)

    def _compute(self, bed):
        forces = self._values(bed)
        fit = distributions.fit_forces(forces, self.m, "pw" if self.contact == "pw" else "pp")
        return {"fit": fit, "forces": forces, "samples": _normalised(forces)}

    fit = _Result("The maximum-likelihood fit (distributions.DistributionFit).")
    forces = _Result("The forces of the contact set [N].")
    samples = _Result("The forces over their mean, f / f_av.")


class ContactRadiusDistribution(_ContactDistribution):
    """The contact-radius distribution of one contact set, fitted by maximum likelihood (distributions.py):
    `P(a/a_av) ~ x^(3(gamma-1)) exp[-(lambda |x^3 - a_0|)^alpha]`.

    Settings: contact ("pp", "pp_near_wall" or "pw", as ForceDistribution), eps_tol and gap_in_radii as in
    Coordination.

    Results: fit (distributions.DistributionFit), contact_radii (the fitted radii [m]), samples (a / a_av) and
    limit: where the fit's four parameters are not all identifiable, the form's two-parameter limit
    (radius_limit.fit_radius_limit, its JSON dict, as `compacta analyze` adds it), else None. compute raises
    FitError with fewer than 50 contacts."""

    _column = "contact_radius"

    def __init__(self, contact: str = "pp", eps_tol: float | None = None, gap_in_radii: float | None = None):
        super().__init__(contact, eps_tol, gap_in_radii)

    def _compute(self, bed):
        radii = self._values(bed)
        fit = distributions.fit_radii(radii)
        limit = None
        if not fit.identifiable:
            try:
                limit = radius_limit.fit_radius_limit(radii)
            except FitError:        # as compacta analyze: no limit where even that cannot be fitted
                limit = None
        return {"fit": fit, "contact_radii": radii, "samples": _normalised(radii), "limit": limit}

    fit = _Result("The maximum-likelihood fit (distributions.DistributionFit).")
    contact_radii = _Result("The contact radii of the contact set [m].")
    samples = _Result("The contact radii over their mean, a / a_av.")
    limit = _Result("The two-parameter limit's fit where the form is not identifiable, else None.")
