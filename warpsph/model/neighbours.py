"""The neighbour query: a ``wp.HashGrid`` whose cell size is the support radius 2 h_max (or a
typical h's, see force_model.ForceModel.refit_grid), kept in two copies.

Memory order: the grid built over the particles' positions gives their cell order (Warp's
``hash_grid_point_id``); the positions (and, after the density pass, h) are then copied into
that order and a second grid of the same dims and cell is built over the copies. The pair loops
query the second one: a cell's candidates are contiguous in memory, and only the pairs that pass
the distance test read the other per-particle arrays, through ``order``. Both grids bucket the
same coordinates into the same cells and keep each cell's particles in index order, so the
candidates come in exactly the order of a query of the first grid (the sums are unchanged).

The grid's dimensions are chosen from the particles' extent so that dims x cell covers the
occupied box (Warp wraps cell coordinates modulo the dims, so particles that leave the box are
still found, only more slowly). In 1-D the grid is ``HashGrid(n_cells, 1, 1)``.
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

#: The cell-ordered copy (see the module docstring) from this many particles on, in 2-D and 3-D;
#: below, the copy and the second grid build cost more than the ordered reads save (measured:
#: 15 % of a 400-particle tube step). Never in 1-D: a tube's particles stay in index order along
#: x, so the copy gains nothing (12 800-particle tube, one thread: density and force loops
#: 1.42 + 3.03 ms with it, 1.42 + 3.00 ms without) and its second build and gather cost 0.6 ms
#: of a 6.7 ms step (one thread; docs/performance-small-runs.md).
CELL_ORDER_ABOVE = 2048

# Upper bound on grid cells: the grid stores two int32 per cell; beyond this a larger cell
# count only costs memory, since the occupied cells are at most one per particle.
_MAX_CELLS_FACTOR = 4
_MAX_CELLS = 1 << 24


class NeighbourGrid:
    """Hash grid over particle positions; rebuilt from the positions before every force pass."""

    def __init__(
        self,
        particle_count: int,
        dimension: int,
        device,
        scalar_type,
        levels: int = 0,
        support: float = 2.0,
        points=None,
        h=None,
        active_grids: bool = False,
    ):
        """``levels`` > 0 also keeps that many grouped grids for the h levels (see LevelGrids);
        ``support`` is the kernel's support radius / h; ``active_grids``: the level grids also
        keep grids of the active particles (individual time steps, LevelGrids). In 1-D, below CELL_ORDER_ABOVE particles
        (or when ``points``/``h``, the arrays the grid will be built from, are not given) there is
        no copy: the "sorted" arrays are ``points`` and ``h`` themselves, ``order`` the identity
        and the sorted grid the grid."""
        self.particle_count = particle_count
        self.levels = (
            LevelGrids(levels, device, scalar_type, particle_count, support, active_grids=active_grids)
            if levels
            else None
        )
        self.cell_ordered = points is None or (dimension > 1 and particle_count >= CELL_ORDER_ABOVE)
        if self.cell_ordered:
            self.order = wp.zeros(particle_count, dtype=wp.int32, device=device)
            vector = wp.vec3d if scalar_type == wp.float64 else wp.vec3f
            self.sorted_points = wp.zeros(particle_count, dtype=vector, device=device)
            self.sorted_h = wp.zeros(particle_count, dtype=scalar_type, device=device)
        else:
            self.order = wp.array(np.arange(particle_count, dtype=np.int32), device=device)
            self.sorted_points, self.sorted_h = points, h
        self.sorted_grid = None
        self.dimension = dimension
        self.device = device
        self.scalar_type = scalar_type
        self.cell_size = None
        self.dims = None
        self.grid = None
        self.version = 0  # bumped whenever the grid is reallocated (captured graphs hold its id)
        self.period = (0.0, 0.0, 0.0)  # box length per axis of the last fit (0 = open)

    def fit(self, positions: np.ndarray, support_radius: float, period=(0.0, 0.0, 0.0)) -> None:
        """Choose cell size and dims for the current extent (host positions, shape (N, 3)).

        ``period``: the box length per axis (0 = open). With periodic axes the cell is
        P_min / floor(P_min / support) >= the support (P_min the shortest period) and every
        periodic axis gets dims_a x cell = P_a, so Warp's wrapping of cell coordinates modulo
        dims_a puts x and x + P_a into the same cell and every neighbour across the boundary is
        a candidate (the pair loops take minimum-image separations). That needs each period to
        be a whole multiple of the shortest (ValueError otherwise)."""
        cell = float(support_radius)
        if not (cell > 0.0 and math.isfinite(cell)):
            raise ValueError(f"support radius must be positive and finite, got {support_radius}")
        period = tuple(float(p) for p in period) + (0.0,) * (3 - len(tuple(period)))
        self.period = period
        if any(p > 0.0 for p in period):
            self._fit_periodic(positions, cell, period)
            return
        if self.cell_size is not None and 0.8 < cell / self.cell_size < 1.25:
            cell = self.cell_size  # close enough: keep the grid (and the captured graphs)
        finite = positions[np.all(np.isfinite(positions), axis=1)]
        extent = finite.max(axis=0) - finite.min(axis=0) if len(finite) else np.zeros(3)
        cap = min(_MAX_CELLS, max(64, _MAX_CELLS_FACTOR * self.particle_count))
        dims = [1, 1, 1]
        for axis in range(self.dimension):
            dims[axis] = max(1, int(math.ceil(extent[axis] / cell)) + 1)
        # shrink evenly if the box has more cells than the cap allows (never wrong, only slower)
        while dims[0] * dims[1] * dims[2] > cap:
            dims = [max(1, (d + 1) // 2) for d in dims]
        dims = tuple(dims)
        # Keep the current grid while it still covers the box and is not more than 8x too large:
        # reallocating invalidates captured step graphs, which then have to be captured again.
        keep = (
            self.dims is not None
            and cell == self.cell_size
            and all(d >= n for d, n in zip(self.dims, dims))
            and np.prod(self.dims) <= 8 * np.prod(dims)
        )
        if not keep:
            # headroom so that a slowly expanding box does not reallocate at every output
            dims = (
                tuple(min(d + max(1, d // 4), d * 2) if d > 1 else 1 for d in dims) if self.dims is not None else dims
            )
            while dims[0] * dims[1] * dims[2] > cap:
                dims = tuple(max(1, (d + 1) // 2) for d in dims)
            self.grid = wp.HashGrid(*dims, device=self.device, dtype=self.scalar_type)
            self.grid.reserve(self.particle_count)
            self.dims = dims
            self.cell_size = cell
            self._reallocated()

    def _fit_periodic(self, positions: np.ndarray, support_radius: float, period: tuple) -> None:
        shortest = min(p for p in period if p > 0.0)
        n_cells = max(1, int(math.floor(shortest / support_radius)))
        axis0 = next(a for a, p in enumerate(period) if p == shortest)
        if (
            self.cell_size is not None
            and self.dims is not None
            and math.isclose(self.dims[axis0] * self.cell_size, shortest, rel_tol=1e-12)
        ):
            if 0.8 < (shortest / n_cells) / self.cell_size < 1.25:
                n_cells = int(round(shortest / self.cell_size))  # close enough: keep the cell (and the captured graphs)
        cell = shortest / n_cells
        finite = positions[np.all(np.isfinite(positions), axis=1)]
        extent = finite.max(axis=0) - finite.min(axis=0) if len(finite) else np.zeros(3)
        dims = [1, 1, 1]
        for axis in range(self.dimension):
            if period[axis] > 0.0:
                multiple = period[axis] / shortest
                if abs(multiple - round(multiple)) > 1e-9 * multiple:
                    raise ValueError(
                        f"periodic lengths must be whole multiples of the shortest ({shortest:g}), "
                        f"got {period[axis]:g} along axis {axis}"
                    )
                dims[axis] = int(round(multiple)) * n_cells
            else:
                dims[axis] = max(1, int(math.ceil(extent[axis] / cell)) + 1)
        dims = tuple(dims)
        if self.dims != dims or self.cell_size != cell:
            self.grid = wp.HashGrid(*dims, device=self.device, dtype=self.scalar_type)
            self.grid.reserve(self.particle_count)
            self.dims = dims
            self.cell_size = cell
            self._reallocated()

    def restore(self, dims, cell_size: float) -> None:
        """Recreate the grid with given dims and cell (resuming: the neighbour order, and so the
        floating-point sums, then match the uninterrupted run bit for bit)."""
        dims = tuple(int(d) for d in dims)
        self.grid = wp.HashGrid(*dims, device=self.device, dtype=self.scalar_type)
        self.grid.reserve(self.particle_count)
        self.dims = dims
        self.cell_size = float(cell_size)
        self._reallocated()

    def _reallocated(self) -> None:
        self.version += 1
        if self.cell_ordered:
            self.sorted_grid = wp.HashGrid(*self.dims, device=self.device, dtype=self.scalar_type)
            self.sorted_grid.reserve(self.particle_count)
        else:
            self.sorted_grid = self.grid
        if self.levels is not None:
            self.levels.fit(self.dims, self.cell_size, periodic=tuple(p > 0.0 for p in self.period))

    def build(self, points: wp.array) -> None:
        """Bucket the points (device vec3 array) into the grid, copy them into its cell order and
        bucket the copies into the sorted grid (see the module docstring)."""
        from warpsph.kernels import hydro

        self.grid.build(points, self.cell_size)
        if not self.cell_ordered:
            return
        wp.launch(
            hydro.gather_cell_order,
            dim=self.particle_count,
            inputs=[self.id, points],
            outputs=[self.order, self.sorted_points],
            device=self.device,
        )
        self.sorted_grid.build(self.sorted_points, self.cell_size)

    def sort_h(self, h: wp.array) -> None:
        """sorted_h = h in cell order (after the density pass has set h)."""
        from warpsph.kernels import hydro

        if not self.cell_ordered:
            return
        wp.launch(
            hydro.gather_values,
            dim=self.particle_count,
            inputs=[self.order, h],
            outputs=[self.sorted_h],
            device=self.device,
        )

    @property
    def id(self):
        return wp.uint64(self.grid.id)

    @property
    def sorted_id(self):
        return wp.uint64(self.sorted_grid.id)


class LevelGrids:
    """Grouped hash grids, one per smoothing-length level, for the pairs a gather misses.

    With adaptive h the pair terms act where r_ij < support max(h_i, h_j). The force loop takes
    the pairs with r < support h_i from the ordinary grid (a gather over the particle's own
    support) and the rest, where j's larger support reaches i, from these grids: level l holds
    the particles with h in (cap_(l-1), cap_l], cap_l = h_ref 2^l, h_ref = cell / support of the
    ordinary grid (the top level is open-ended); grid l's cells are support cap_l wide (the top
    one twice the cap below it), and a particle queries only the levels whose h range overlaps
    (h_i, reach_i], out to support min(reach_i, cap_l): at most 27 cells each, and only that
    level's particles (the grids are grouped by level, Warp's grouped build). Everything here
    follows from the ordinary grid's dims and cell, so a resumed run rebuilds the same grids.

    With ``active_grids`` (individual time steps) each level's geometry also has a grid of the
    active particles (grouped by activity, group 1): an inactive particle of level l finds the
    active particles inside its support, support h <= support cap_l = level l's cell, in at
    most 27 of its cells (the reach marks pass, kernels/pairs/reach_marks.py).
    """

    #: h ratio between consecutive levels
    factor = 2.0

    def __init__(
        self, count: int, device, scalar_type, particle_count: int, support: float, active_grids: bool = False
    ):
        self.count = int(count)
        self.with_active = bool(active_grids)
        self.active_grids = []
        self.active_groups = wp.zeros(particle_count, dtype=wp.int32, device=device) if active_grids else None
        self.active_ids = wp.zeros(self.count, dtype=wp.uint64, device=device) if active_grids else None
        self.support = float(support)
        self.device = device
        self.scalar_type = scalar_type
        self.particle_count = particle_count
        self.grids = []
        self.shapes = []  # each level grid's dims
        self.cells = []
        self.groups = wp.zeros(particle_count, dtype=wp.int32, device=device)
        self.ids = wp.zeros(self.count, dtype=wp.uint64, device=device)
        self.caps = wp.zeros(self.count, dtype=scalar_type, device=device)

    def fit(self, dims, cell: float, periodic=(False, False, False)) -> None:
        """Allocate the level grids for an ordinary grid of ``dims`` x ``cell`` (support h_ref).

        Along ``periodic`` axes a level grid must wrap where the box does (level dims x level
        cell = dims x cell): the level cell is then cell x n / n_l >= cell x scale, with n the
        fewest periodic dims (the others are whole multiples of it, see NeighbourGrid.fit) and
        n_l = floor(n / scale)."""
        self.grids, self.cells, self.shapes, self.active_grids, caps = [], [], [], [], []
        periodic_dims = [d for d, p in zip(dims, periodic) if p]
        for level in range(self.count):
            scale = self.factor**level if level < self.count - 1 else self.factor ** (self.count - 1)
            if periodic_dims:
                n = min(periodic_dims)
                n_level = max(1, int(n // scale))
                level_cell = float(cell) * n / n_level
                level_dims = tuple(
                    (d // n) * n_level if p else (max(1, int(math.ceil(d * cell / level_cell))) if d > 1 else 1)
                    for d, p in zip(dims, periodic)
                )
            else:
                level_cell = float(cell) * scale
                level_dims = tuple(max(1, int(math.ceil(d / scale))) if d > 1 else 1 for d in dims)
            grid = wp.HashGrid(*level_dims, device=self.device, dtype=self.scalar_type)
            grid.reserve(self.particle_count, with_groups=True)
            self.grids.append(grid)
            if self.with_active:
                active = wp.HashGrid(*level_dims, device=self.device, dtype=self.scalar_type)
                active.reserve(self.particle_count, with_groups=True)
                self.active_grids.append(active)
            self.shapes.append(level_dims)
            self.cells.append(level_cell)
            caps.append(float(cell) / self.support * self.factor**level if level < self.count - 1 else 1.0e30)
        self.ids.assign(np.array([g.id for g in self.grids], dtype=np.uint64))
        if self.with_active:
            self.active_ids.assign(np.array([g.id for g in self.active_grids], dtype=np.uint64))
        self.caps.assign(wp.array(caps, dtype=self.scalar_type, device="cpu"))

    def build(self, points: wp.array) -> None:
        """Bucket the points into every level grid, grouped by ``groups`` (set on the device)."""
        for grid, cell in zip(self.grids, self.cells):
            grid.build(points, cell, groups=self.groups)

    def build_active(self, points: wp.array) -> None:
        """Bucket the points into every level's active grid, grouped by ``active_groups`` (1:
        active; set on the device)."""
        for grid, cell in zip(self.active_grids, self.cells):
            grid.build(points, cell, groups=self.active_groups)
