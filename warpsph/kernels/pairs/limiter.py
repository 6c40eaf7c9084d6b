"""The time-step limiter of individual time steps (Saitoh & Makino 2009) with wake-up (Durier &
Dalla Vecchia 2012): neighbours' time bins differ by at most LIMITER_BINS.

After the active particles' closing kicks, each active particle i holds a tentative bin k_i (the
largest step its own limit allows, warpsph/kernels/timebins.py). One pass over the pairs
r < support max(h_i, h_j) of each active i:

    floor_i = max_j k_j - LIMITER_BINS        i's final bin is max(k_i, floor_i) (a finer step)
    wake_j  = max(wake_j, k_final_i - LIMITER_BINS)   for inactive j with k_j < k_final_i - LIMITER_BINS

The first pass also finds the coarsest bin of i's inactive neighbours; the second (wake) pass
runs only for the i where that bin is below k_final_i - LIMITER_BINS.

so an active particle never takes a step more than 2^LIMITER_BINS times its neighbours', and an
inactive neighbour whose step is that much longer than i's new one (a cold particle reached by a
shock) is woken: its current step is cut to end at the next tick of bin wake_j
(timebins.wake_up). wake_j is an atomic max over the i that reach j, so the result does not
depend on thread order.

With the pair list (``HydroScheme.pair_list``, pair_list.py) both passes walk the pairs the force
pass of the substep recorded for i instead of querying the grid (the grid where they did not fit).
"""

import functools

import warp as wp

from ..smoothing import support_factor
from .pair_list import listed_sweep
from .pass_kernel import PairPass, Traversal, inactive, pass_kernel, sweep_function
from .structs import neighbours, particles

#: the largest bin difference between neighbours (a factor 4 in step, Saitoh & Makino 2009)
LIMITER_BINS = 2
#: above any bin (the coarsest inactive neighbour of a particle that has none)
NO_BIN = 1 << 30


@functools.cache
def limiter_context(scalar):
    P = particles(scalar)

    @wp.struct
    class LimiterContext:
        p: P
        time_bin: wp.array(dtype=wp.int32)  # k_j (active: the tentative new bin)
        bin_floor: wp.array(dtype=wp.int32)  # out: floor_i of the active particles
        wake: wp.array(dtype=wp.int32)  # out: the bin an inactive j is woken into (-1: none)
        pair_list: wp.array2d(dtype=wp.int32)  # the force pass's pairs of each active i (pair_list.py)
        pair_count: wp.array(dtype=wp.int32)

    return LimiterContext


@functools.cache
def _particle_i(scalar):
    @wp.struct
    class LimiterParticle:
        i: int
        k: int  # final bin of i (second loop)
        hi: scalar
        support_h: scalar
        s_i2: scalar  # (support h_i)^2

    return LimiterParticle


@functools.cache
def limiter_kernel(scheme, scalar):
    """The limiter pass (module docstring) of ``scheme`` in precision ``scalar``."""
    KIND = scheme.kernel
    Particle = _particle_i(scalar)
    Context = limiter_context(scalar)

    @wp.func
    def finest(c: Context, me: Particle, acc: wp.vec2i, j: int, dx: wp.types.vector(3, scalar), hj: scalar):
        # acc = (finest bin of i's neighbours, coarsest bin of its inactive neighbours)
        r2 = wp.dot(dx, dx)
        if j != me.i and r2 < wp.max(me.s_i2, me.support_h * me.support_h * hj * hj):
            k_j = c.time_bin[j]
            acc[0] = wp.max(acc[0], k_j)
            if c.p.active[j] == scalar(0.0):
                acc[1] = wp.min(acc[1], k_j)
        return acc

    @wp.func
    def wake(c: Context, me: Particle, acc: int, j: int, dx: wp.types.vector(3, scalar), hj: scalar):
        r2 = wp.dot(dx, dx)
        if j != me.i and r2 < wp.max(me.s_i2, me.support_h * me.support_h * hj * hj):
            if c.p.active[j] == scalar(0.0) and c.time_bin[j] < me.k - LIMITER_BINS:
                wp.atomic_max(c.wake, j, me.k - LIMITER_BINS)
                acc += 1
        return acc

    traversal = Traversal.of(scheme, pair_support=True)  # the pairs and query of the force pass
    LIST = scheme.pair_list
    # with the pair list the force pass's pairs of i, and the grid where they did not fit
    first_sweep = listed_sweep(finest, traversal, LIST) if LIST else None
    wake_sweep = listed_sweep(wake, traversal, LIST) if LIST else sweep_function(wake, traversal)

    @wp.func
    def init(c: Context, i: int, part: int):
        hi = c.p.h[i]
        me = Particle()
        me.i = i
        me.hi = hi
        me.support_h = support_factor(KIND, hi)
        me.s_i2 = me.support_h * me.support_h * hi * hi
        return me, wp.vec2i(0, NO_BIN)

    @wp.func
    def end(c: Context, nb: neighbours(scalar), me: Particle, k_nb: wp.vec2i):
        floor = k_nb[0] - LIMITER_BINS
        c.bin_floor[me.i] = floor
        me.k = wp.max(c.time_bin[me.i], floor)
        # the second pass only where some inactive neighbour is too coarse (rare once the bins of
        # neighbours are within LIMITER_BINS, which is what the limiter maintains)
        if k_nb[1] < me.k - LIMITER_BINS:
            wake_sweep(c, nb, me, int(0))

    # only the active particles (the limiter runs with individual time steps only)
    return pass_kernel(
        PairPass(
            "time_step_limiter", Context, scalar, traversal, init, end, finest, solve=first_sweep, skip=inactive(scalar)
        )
    )
