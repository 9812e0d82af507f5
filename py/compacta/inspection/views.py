"""Numpy views of one state: its particles, pair contacts and wall contacts.

A view holds the state it belongs to and the rows it shows; indexing a view with a boolean mask or an
index array gives a smaller view of the same state (`state.particles[state.bulk]`). Every column is a
plain numpy array, computed once per state.
"""
from __future__ import annotations

import numpy as np


class _View:
    """Rows `index` of a table of length `size` owned by a State."""

    _columns: tuple = ()
    _what = "rows"

    def __init__(self, state, index=None):
        self._state = state
        self.index = np.arange(self._size()) if index is None else np.asarray(index, np.int64)

    def _size(self) -> int:
        raise NotImplementedError

    def __len__(self):
        return int(self.index.size)

    def __getitem__(self, selection):
        selection = np.asarray(selection)
        if selection.dtype == bool:
            if selection.shape != (len(self),):
                raise IndexError(f"a boolean selection of {self._what} needs {len(self)} entries, "
                                 f"got shape {selection.shape}")
            return type(self)(self._state, self.index[selection])
        if selection.dtype.kind not in "iu":
            raise IndexError(f"select {self._what} with a boolean mask or integer indices, "
                             f"got {selection.dtype}")
        return type(self)(self._state, self.index[selection])

    def _column(self, table: dict, name: str) -> np.ndarray:
        return table[name][self.index]

    def as_dict(self) -> dict:
        """Every column as a dict of numpy arrays (e.g. for pandas.DataFrame)."""
        return {name: getattr(self, name) for name in self._columns}

    def __repr__(self):
        return f"<{type(self).__name__}: {len(self)} {self._what} of {self._state.label}>"


def _per_particle_column(name: str, doc: str) -> property:
    """A column of the state's per-particle contact sums (State.per_particle, computed once per state)."""
    return property(lambda self: self._state.per_particle[name][self.index], doc=doc)


def _laguerre_column(name: str, doc: str) -> property:
    """A per-particle column of the state's Laguerre cells (compacta.stats.laguerre.LaguerreCells)."""
    return property(lambda self: getattr(self._state.laguerre, name)[self.index], doc=doc)


class Particles(_View):
    """Particles of a state. Columns: position (n, 3), x, y, z, radius, r_perp (distance from the die
    axis), contacts (non-zero contacts, pairs and walls, SPEC section 5's eps_tol), overlap_sum (sum of
    the contacts' overlap gamma), force_sum (sum of contact force magnitudes: the load a particle carries),
    net_force (vector sum of its contact forces, the equilibrium residual) and net_force_magnitude, q6
    (Steinhardt q6 over geometric neighbours, compacta.stats.structure); from the Laguerre cells
    (state.laguerre): cell_volume, cell_centroid, local_density, displaced_volume and free_volume."""

    _columns = ("position", "radius", "contacts", "overlap_sum", "force_sum", "net_force_magnitude")
    _what = "particles"

    def _size(self):
        return self._state.n

    @property
    def position(self):
        return self._state.positions[self.index]

    @property
    def x(self):
        return self.position[:, 0]

    @property
    def y(self):
        return self.position[:, 1]

    @property
    def z(self):
        return self.position[:, 2]

    @property
    def r_perp(self):
        return np.hypot(self.x, self.y)

    @property
    def radius(self):
        return self._state.radii[self.index]

    contacts = _per_particle_column("contacts", "Non-zero contacts, pairs and walls (SPEC section 5's eps_tol).")
    overlap_sum = _per_particle_column("overlap_sum", "Sum of the contacts' overlap gamma (m).")
    force_sum = _per_particle_column("force_sum", "Sum of the contact force magnitudes: the load a particle "
                                                  "carries (N).")
    net_force = _per_particle_column("net_force", "Vector sum of its contact forces, the equilibrium residual "
                                                  "(n, 3; N).")

    @property
    def net_force_magnitude(self):
        return np.linalg.norm(self.net_force, axis=1)

    @property
    def q6(self):
        return self._state.q6[self.index]

    # ---- Laguerre cells (state.laguerre, computed on first use)
    cell_volume = _laguerre_column("volume", "Volume of the particle's Laguerre (power) cell in the die (m^3); 0 "
                                             "for a hidden particle.")
    cell_centroid = _laguerre_column("centroid", "Centroid of the particle's cell (n, 3).")
    local_density = _laguerre_column("local_density", "Volume of the sphere inside its own cell over the cell's "
                                                      "volume (NaN for a hidden particle).")
    displaced_volume = _laguerre_column("displaced_volume", "Sphere material outside its own cell (overlap and "
                                                            "wall caps), m^3.")
    free_volume = _laguerre_column("free_volume", "Cell volume the sphere leaves empty, m^3.")


class _ContactView(_View):
    """A view of one of the state's contact tables (`_table`, the State attribute that holds it): its columns
    are the table's, read as attributes."""

    _table = ""

    def _size(self):
        return int(getattr(self._state, self._table)[self._columns[0]].size)

    def __getattr__(self, name):
        if name in self._columns:
            return self._column(getattr(self._state, self._table), name)
        raise AttributeError(name)

    def __dir__(self):                      # tab completion in IPython lists the columns
        return sorted(set(super().__dir__()) | set(self._columns))


class Pairs(_ContactView):
    """Pair contacts of a state (positive overlap, as recorded). Columns: i, j (particle indices),
    overlap (gamma, m), force (N), contact_radius (m), normal (unit, from i to j), nonzero (gamma/(R_i+R_j)
    above eps_tol)."""

    _columns = ("i", "j", "overlap", "force", "contact_radius", "normal")
    _what = "pair contacts"
    _table = "pair_table"

    @property
    def nonzero(self):
        return self._state.nonzero_pairs[self.index]

    @property
    def branch(self):
        """x_j - x_i (n, 3) [m]."""
        p = self._state.positions
        return p[self.j] - p[self.i]


class WallContacts(_ContactView):
    """Wall contacts of a state. Columns: particle, wall (index into state.wall_names), wall_name,
    overlap (gamma_w = 2 delta, m), force (N), contact_radius (m), normal (from the wall into the bed),
    nonzero."""

    _columns = ("particle", "wall", "overlap", "force", "contact_radius", "normal")
    _what = "wall contacts"
    _table = "wall_table"

    @property
    def wall_name(self):
        names = np.asarray(self._state.wall_names + ["?"], dtype=object)
        return names[np.where(self.wall < len(self._state.wall_names), self.wall, -1)]

    @property
    def nonzero(self):
        return self._state.nonzero_walls[self.index]

    def on(self, wall: str) -> "WallContacts":
        """The contacts with one wall, by name (e.g. "upper_punch")."""
        if wall not in self._state.wall_names:
            raise KeyError(f"no wall named {wall!r} (walls: {self._state.wall_names})")
        return self[self.wall == self._state.wall_names.index(wall)]
