"""The reach marks of the inactive particles (individual time steps, 2-D/3-D adaptive h).

The force pass of an active particle i takes the pairs with r_ij < support max(h_i, h_j), so its
query must reach support reach_i with reach_i >= h_j for every j whose support contains x_i
(kernels/hydro.reach_combine). Under global steps every particle's density pass marks the
particles inside its support with its h (density.py). Under individual time steps only the
active particles run that pass, so their marks are there, and this pass adds those of the
inactive ones: every inactive j raises reach_parts[part, k] to h_j for each *active* k with
r_jk < support h_j, at the substep's drifted positions and predicted h_j (the values the force
pass reads). Inactive targets get no marks from inactive sources; no pass needs them (the force
pass and the limiter evaluate active particles, the pair kicks' halo particles exchange only
with active ones).

Particle j finds the active particles in its support from the active grid of its own h level
(neighbours.LevelGrids, ``active_grids``: one grid per level, grouped by activity): level l's
cells are support cap_l >= support h_j wide, so the query touches at most 27 cells and returns
only active particles. An inactive particle with no active particle near pays those 27 cell
lookups.

The distance test is ``r^2 < (1 + 1e-6) (support h_j)^2``: at least every pair the force pass
takes (a few more marks only widen a query, never change its pairs).
"""

import functools

import warp as wp

from ..smoothing import support_factor
from .neighbour_loop import min_image
from .pass_kernel import PairPass, Traversal, pass_kernel
from .structs import neighbours, particles

#: the distance test's relative margin on (support h_j)^2 (module docstring)
MARGIN = 1.0e-6


@functools.cache
def reach_marks_context(scalar):
    P = particles(scalar)

    @wp.struct
    class ReachMarksContext:
        p: P
        reach_parts: wp.array2d(dtype=scalar)  # out: the marks (one row per thread part)
        active_grids: wp.array(dtype=wp.uint64)  # the active particles' grid of each h level

    return ReachMarksContext


@functools.cache
def _particle_j(scalar):
    @wp.struct
    class MarkingParticle:
        i: int
        part: int
        hi: scalar  # the inactive particle's predicted h
        support_h: scalar

    return MarkingParticle


@functools.cache
def reach_marks_kernel(scheme, scalar):
    """The marks pass (module docstring) of ``scheme`` in precision ``scalar``."""
    KIND, PERIODIC = scheme.kernel, scheme.periodic
    Particle, Context = _particle_j(scalar), reach_marks_context(scalar)

    @wp.func
    def skip(c: Context, i: int):
        return c.p.active[i] != scalar(0.0)

    @wp.func
    def init(c: Context, i: int, part: int):
        hi = c.p.h[i]
        me = Particle()
        me.i = i
        me.part = part
        me.hi = hi
        me.support_h = support_factor(KIND, hi)
        return me, int(0)

    @wp.func
    def solve(c: Context, nb: neighbours(scalar), me: Particle, unused: int):
        # (a pass's sums: this one has none, it only writes the marks)
        hj = me.hi
        radius = me.support_h * hj
        r2_max = scalar(1.0 + MARGIN) * radius * radius
        xj = c.p.points[me.i]
        # the active grid of j's h level (kernels/hydro.h_levels, from this substep's h)
        query = wp.hash_grid_query(c.active_grids[nb.level_of[me.i]], xj, radius, 1)
        k = int(0)
        while wp.hash_grid_query_next(query, k):
            dx = xj - c.p.points[k]
            if wp.static(PERIODIC):
                dx = min_image(dx, nb.periods)
            if wp.dot(dx, dx) < r2_max:
                wp.atomic_max(c.reach_parts, me.part, k, hj)
        return unused

    @wp.func
    def end(c: Context, nb: neighbours(scalar), me: Particle, unused: int):
        pass

    return pass_kernel(
        PairPass(
            "reach_marks",
            Context,
            scalar,
            Traversal.of(scheme, pair_support=False),
            init,
            end,
            solve=solve,
            skip=skip,
        )
    )
