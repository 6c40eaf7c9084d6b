"""The pair list of individual time steps: the force pass records the pairs the limiter sweeps again.

With individual time steps and the limiter (``HydroScheme.pair_list`` = capacity K > 0), the force
pass of each active particle i writes the j it takes (j != i, r_ij < support max(h_i, h_j)), in
traversal order, into row ``pair_list[i]`` (K entries) and their number into ``pair_count[i]``,
also where it exceeds K (the row then holds only the first K). Between the force pass and the
limiter of a substep neither positions nor h change (the closing kicks change velocities and
energies), so the limiter's pairs are exactly these: it walks the row instead of querying the
grid, which visits several times more candidates than it takes, and queries the grid as before
only for the particles whose pairs did not fit. The limiter's folds (max, min, atomic max, a
count) do not depend on the order of j, so its results are the grid sweep's bit for bit.

Every active particle's row is rewritten by the force pass of the substep that reads it, so the
rows are not checkpointed: a resumed block evaluates the forces before its first limiter.
"""

from typing import Any

import warp as wp

from .neighbour_loop import min_image
from .pass_kernel import default_centre, sweep_function


@wp.func
def record_pair(pair_list: Any, i: int, listed: int, j: int, capacity: int):
    """Pair (i, j) as the listed-th of i (written where it fits); returns the new count."""
    if listed < capacity:
        pair_list[i, listed] = j
    return listed + 1


def list_walk(pair, periodic: bool, with_h: bool = True):
    """``walk(c, nb, me, acc, i, count) -> acc``: ``pair`` folded over the first ``count`` entries
    of row i of ``c.pair_list``, with dx = x_i - x_j from ``c.p.points`` (minimum image in a
    periodic box) and h_j = ``c.p.h[j]`` (``with_h``; else h_j is passed as 0 and not read): the
    values the grid sweep reads."""

    @wp.func
    def walk(c: Any, nb: Any, me: Any, acc: Any, i: int, count: int):
        p = c.p
        xi = p.points[i]
        out = acc
        for m in range(count):
            j = c.pair_list[i, m]
            dx = xi - p.points[j]
            if wp.static(periodic):
                dx = min_image(dx, nb.periods)
            hj = type(xi[0])(0.0)
            if wp.static(with_h):
                hj = p.h[j]
            out = wp.static(pair)(c, me, out, j, dx, hj)
        return out

    return walk


def listed_sweep(pair, traversal, capacity: int, centre=default_centre):
    """``sweep(c, nb, me, acc) -> acc`` (pass_kernel.sweep_function's signature): ``pair`` folded
    over particle i's listed pairs (``c.pair_list``, ``c.pair_count``; list_walk); the grid sweep
    where i's pairs did not fit."""
    grid_sweep = sweep_function(pair, traversal, centre)
    walk = list_walk(pair, traversal.periodic)

    @wp.func
    def sweep(c: Any, nb: Any, me: Any, acc: Any):
        i, hi, support_h = wp.static(centre)(me)
        count = c.pair_count[i]
        out = acc
        if count > capacity:
            out = grid_sweep(c, nb, me, acc)
        else:
            out = walk(c, nb, me, acc, i, count)
        return out

    return sweep
