"""The one neighbour traversal of every pair kernel: which j a particle i meets, in which order.

``neighbour_loop(pair, ...)`` returns a Warp function that walks the candidates of particle i
and folds ``pair`` over them:

    acc = pair(ctx, me, acc, j, dx, h_j)      dx = x_i - x_j (minimum image in a periodic box)

``ctx`` holds what the pair function reads (particle struct, coefficients), ``me`` the values of
particle i, ``acc`` the sums; the pair function tests r_ij against its own support and returns
the updated ``acc``. The traversal is fixed when the kernel is generated:

  cell_ordered  candidates are the grid's cell-ordered copies (contiguous per cell: neighbouring
                threads share them in cache); j = order[k]. Otherwise the particles themselves.
  levels > 0    (2-D/3-D adaptive h, neighbours.LevelGrids) the particles are grouped by h level:
                the first query, out to support min(reach_i, cap of i's level), takes the j of
                levels <= i's; each higher level whose h range reaches below reach_i is queried
                in its own grid (its cells sized to its h), so every pair is taken once.
  periodic      separations are minimum images over the box periods (nb.periods: one length per
                axis, 0 = open).
  with_h        pass h_j (else h_j is passed as h_i and not read).

``wp.hash_grid_query`` returns every particle of the cells the query's box touches, so the pair
function must test the distance itself.
"""

from typing import Any

import warp as wp


@wp.func
def min_image(dx: Any, periods: Any):
    """Minimum-image separation in a box of lengths ``periods`` (0 on an open axis)."""
    out = dx
    for a in range(3):
        period = periods[a]
        if period > type(period)(0.0):
            if wp.abs(dx[a]) > type(period)(0.5) * period:
                out[a] = dx[a] - period * wp.floor(dx[a] / period + type(period)(0.5))
    return out


def neighbour_loop(pair, cell_ordered: bool = True, levels: int = 0, periodic: bool = False, with_h: bool = False):
    """The traversal (see the module docstring) folding ``pair`` over particle i's candidates.

    The returned function is ``loop(p, nb, ctx, me, acc, i, xi, hi, radius, reach_i, level_i,
    support_h) -> acc``: ``radius`` is the first query's, ``reach_i``, ``level_i`` and
    ``support_h`` (support / h) are read only with levels."""

    @wp.func
    def loop(
        p: Any,
        nb: Any,
        ctx: Any,
        me: Any,
        acc: Any,
        i: int,
        xi: Any,
        hi: Any,
        radius: Any,
        reach_i: Any,
        level_i: int,
        support_h: Any,
    ):
        if wp.static(cell_ordered):
            query = wp.hash_grid_query(nb.grid, xi, radius)
        else:
            query = wp.hash_grid_query(nb.plain_grid, xi, radius)
        level = int(-1)
        while level < wp.static(levels):
            k = int(0)
            while wp.hash_grid_query_next(query, k):
                # a level grid holds the particles themselves
                j = k
                xj = xi
                hj = hi
                if wp.static(cell_ordered):
                    if level < 0:
                        j = nb.order[k]
                        xj = nb.sorted_points[k]
                        if wp.static(with_h):
                            hj = nb.sorted_h[k]
                    else:
                        xj = p.points[k]
                        if wp.static(with_h):
                            hj = p.h[k]
                else:
                    xj = p.points[k]
                    if wp.static(with_h):
                        hj = p.h[k]
                dx = xi - xj
                if wp.static(periodic):
                    dx = min_image(dx, nb.periods)
                take = True
                if wp.static(levels > 0):
                    if level < 0:
                        take = nb.level_of[j] <= level_i
                if take:
                    acc = wp.static(pair)(ctx, me, acc, j, dx, hj)
            # the next level above i's whose h range (cap_(l-1), cap_l] reaches below reach_i
            if level < 0:
                level = level_i
            level += 1
            if wp.static(levels > 0):
                while level < wp.static(levels) and not (nb.level_cap[level - 1] < reach_i):
                    level += 1
                if level < wp.static(levels):
                    query = wp.hash_grid_query(
                        nb.level_grids[level], xi, support_h * wp.min(reach_i, nb.level_cap[level]), level
                    )
        return acc

    return loop
