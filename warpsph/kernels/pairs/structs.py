"""The particle and neighbour-search arrays a pair kernel reads, as Warp structs (one per precision).

A pair kernel takes one :func:`particles` struct (the state rows Y and the per-particle fields
of the evaluation) and one :func:`neighbours` struct (the hash grids and what the traversal of
neighbour_loop.py needs) instead of a long list of positional arrays. Fields a scheme does not
use are left unset (empty arrays): the scheme's kernels never read them.
"""

import functools

import warp as wp


@functools.cache
def vector_type(scalar):
    return wp.types.vector(3, scalar)


@functools.cache
def particles(scalar):
    """Struct of the particle fields of one force evaluation, in precision ``scalar``."""
    vec = vector_type(scalar)

    @wp.struct
    class Particles:
        points: wp.array(dtype=vec)  # positions x_i (the copy the grid is built from)
        Y: wp.array2d(dtype=scalar)  # state rows (x, v, e) of the evaluation
        mass: wp.array(dtype=scalar)
        h: wp.array(dtype=scalar)  # smoothing lengths
        density: wp.array(dtype=scalar)
        pressure: wp.array(dtype=scalar)
        p_over_rho2: wp.array(dtype=scalar)  # P_i = p_i / rho_i^2, docs/physics.md eqs. 9, 14
        sound_speed: wp.array(dtype=scalar)  # adiabatic c_i
        omega: wp.array(dtype=scalar)  # grad-h factor Omega_i (1 for constant h)
        active: wp.array(dtype=scalar)  # individual time steps: 1 where particle i is evaluated, else 0

    return Particles


@functools.cache
def neighbours(scalar):
    """Struct of the neighbour search: the grids, the cell order and the reach / h-level data."""
    vec = vector_type(scalar)

    @wp.struct
    class Neighbours:
        grid: wp.uint64  # hash grid of the cell-ordered copies (neighbours.NeighbourGrid.sorted_id)
        plain_grid: wp.uint64  # hash grid of the particles themselves (NeighbourGrid.id)
        order: wp.array(dtype=wp.int32)  # order[k]: the particle of cell-ordered copy k
        sorted_points: wp.array(dtype=vec)  # positions in cell order
        sorted_h: wp.array(dtype=scalar)  # h in cell order
        periods: vec  # box length per axis (0: open)
        reduced: wp.array(dtype=scalar)  # the reducer's slots (h_max among them)
        h_max_slot: int
        reach: wp.array(dtype=scalar)  # reach_i >= max h_j over the j that can interact with i
        level_grids: wp.array(dtype=wp.uint64)  # h-level grids (neighbours.LevelGrids)
        level_cap: wp.array(dtype=scalar)  # the largest h of each level
        level_of: wp.array(dtype=wp.int32)  # level of each particle
        cell_width_inv: scalar  # 1 / the grid's cell (the cell-ordered grid has the same cells)
        min_dim: int  # the grid's fewest cells along an axis of more than one cell (1 << 30: none)

    return Neighbours


def fill(struct_type, **fields):
    """A struct of ``struct_type`` with ``fields`` set; a field given as None stays unset (an
    empty array, or 0: what a scheme without that option has, and none of its kernels reads)."""
    out = struct_type()
    for name, value in fields.items():
        if value is not None:
            setattr(out, name, value)
    return out


#: module options of the generated kernels: no adjoint (backward) code, which nothing
#: differentiates and which would double the compile time
NO_ADJOINT = {"enable_backward": False}
