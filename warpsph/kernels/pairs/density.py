"""Summation density (docs/physics.md eq. 6) and, for adaptive h, the h_i = eta (m_i/rho_i)^(1/d) solve.

Constant h: rho_i = sum_j m_j W(r_ij, h_i), self term included; Omega_i = 1.
Adaptive h: Newton-Raphson for the root of f(h) = rho(h) - m_i (eta/h)^d (Price 2012, sec. 3.3),
stepping on the monotonic neighbour number rho h^d / m_i (so a too-large start converges too),
started from the previous h_i, each trial step limited to a factor 2, bisection inside the
bracket of the root when Newton leaves it. On exit
Omega_i = 1 + h_i/(d rho_i) sum_j m_j dW_ij/dh (the grad-h term, Price 2012 eq. 30).
The query radius grows with the trial h, so the grid's cell size only affects speed.
scheme.fast_h: a converged h_i keeps the rho, Omega of its own pass instead of one more pass.
scheme.density_list (2-D/3-D): the first trial queries out to DENSITY_LIST_MARGIN times its
support and lists, in row i of the pair list, the j within that radius in traversal order; a
later trial, and the final pass, whose support lies inside it walks the list instead of querying
the grid (the grid where the row overflowed or h grew past it). A smaller query box visits the
cells it shares with a larger one in the same order, so the walk takes the same pairs in the
same order as the grid: the sums are the same bit for bit. That holds while the larger box
spans fewer cells than the grid along every axis of more than one cell (Warp visits a wider
box's cells once, from the box's start, so two boxes can then take them in different orders):
a particle whose listed box could span the grid takes no list. With individual time steps the
force pass of the same substep rewrites the rows before the limiter reads them (pair_list.py).

Each pass also, as the scheme asks:
  marks (2-D/3-D reach): raises reach_parts[part, j] to h_i for every j inside the support
      (see kernels/hydro.reach_combine): over all passes the row then holds, for each j, at
      least the largest final h_i whose support contains x_j;
  zeta (self-gravity, adaptive softening): sum_{j != i} m_j dphi(r_ij, h_i)/dh_i, the sum in
      zeta_i (Price & Monaghan 2007; the cubic-spline softening, whose support 2 h_i lies inside
      every kernel's support), from the same pairs.
Candidates come in the grid's cell order (neighbour_loop.py), so the sums' order is fixed.
"""

import functools
from typing import Any

import warp as wp

from ...config.scheme import DENSITY_LIST_MARGIN
from ..smoothing import kernel_norm, kernel_shape, kernel_shape_df, softening_dh_shape, support_factor
from .pair_list import list_walk, record_pair
from .pass_kernel import PairPass, Traversal, pass_kernel, skip_inactive, sweep_function
from .structs import neighbours, particles, vector_type


@functools.cache
def density_context(scalar):
    P = particles(scalar)

    @wp.struct
    class DensityContext:
        p: P
        eta: scalar  # h = eta (m/rho)^(1/d)
        h_min: scalar
        h_max_allowed: scalar
        tolerance: scalar  # relative convergence of h
        max_iterations: int
        reach_parts: wp.array2d(dtype=scalar)  # marks (one row per thread part)
        iterations: wp.array(dtype=int)  # out: Newton iterations per particle
        zeta: wp.array(dtype=scalar)  # out (self-gravity): zeta_i
        pair_list: wp.array2d(dtype=wp.int32)  # scheme.density_list: the first trial's candidates per row

    return DensityContext


@functools.cache
def _particle_i(scalar):
    @wp.struct
    class DensityParticle:
        i: int
        part: int
        hi: scalar  # h_i (in the solve: the trial h)
        support_h: scalar  # support radius / h
        support2: scalar  # (support h_i)^2: candidates are tested on r^2
        soft2: scalar  # (2 h_i)^2, the gravitational softening's support
        inv_h: scalar
        d: scalar  # the dimension
        record2: scalar  # scheme.density_list: (the listed radius)^2
        listed: int  # ... and how many candidates lie inside it

    return DensityParticle


@functools.cache
def _sums(scalar):
    @wp.struct
    class DensitySums:
        rho: scalar  # sum_j m_j f(R)
        dwdh: scalar  # sum_j m_j (d f + R f')
        dphidh: scalar  # sum_{j != i} m_j s(R) (smoothing.softening_dh_shape)
        h: scalar  # adaptive h: the solved h_i (the sums above then are rho_i and its derivatives)
        iterations: int
        listed: int  # scheme.density_list: candidates listed so far

    return DensitySums


def _pair(scalar, KIND, DIM, MARK, ZETA, with_dh: bool):
    Particle, Sums = _particle_i(scalar), _sums(scalar)

    @wp.func
    def pair(c: density_context(scalar), me: Particle, acc: Sums, j: int, dx: vector_type(scalar), hj: scalar):
        r2 = wp.dot(dx, dx)
        if r2 < me.support2:
            m_j = c.p.mass[j]
            r = wp.sqrt(r2)
            R = r * me.inv_h
            f = kernel_shape(KIND, DIM, R)
            acc.rho += m_j * f
            if wp.static(with_dh):
                acc.dwdh += m_j * (me.d * f + R * kernel_shape_df(KIND, DIM, R))
            if wp.static(MARK):
                wp.atomic_max(c.reach_parts, me.part, j, me.hi)
            if wp.static(ZETA):
                if r2 < me.soft2 and j != me.i:
                    acc.dphidh += m_j * softening_dh_shape(r * me.inv_h)
        return acc

    return pair


def _traversal(scheme):
    return Traversal.of(scheme, pair_support=False)


def _recording(pair, capacity: int):
    """``pair`` that also lists j in row i of c.pair_list where r_ij^2 < me.record2 (the first
    ``capacity``; the count goes on past it)."""

    @wp.func
    def record(c: Any, me: Any, acc: Any, j: int, dx: Any, hj: Any):
        if wp.dot(dx, dx) < me.record2:
            acc.listed = record_pair(c.pair_list, me.i, acc.listed, j, capacity)
        return wp.static(pair)(c, me, acc, j, dx, hj)

    return record


@wp.func
def _wide_centre(me: Any):
    """The first trial's query: DENSITY_LIST_MARGIN times its support."""
    return me.i, me.hi, me.support_h * type(me.hi)(DENSITY_LIST_MARGIN)


def _walk(pair, periodic: bool):
    """``sweep(c, nb, me, acc)`` over the me.listed candidates of row i (pair_list.list_walk)."""
    walk = list_walk(pair, periodic, with_h=False)

    @wp.func
    def sweep(c: Any, nb: Any, me: Any, acc: Any):
        return walk(c, nb, me, acc, me.i, me.listed)

    return sweep


@functools.cache
def density_fixed_h_kernel(scheme, scalar):
    """rho_i at the particles' own (constant) h_i; Omega_i = 1."""
    KIND, DIM = scheme.kernel, scheme.dimension
    Particle, Sums, Context = _particle_i(scalar), _sums(scalar), density_context(scalar)

    @wp.func
    def init(c: Context, i: int, part: int):
        hi = c.p.h[i]
        me = Particle()
        me.i = i
        me.hi = hi
        me.support_h = support_factor(KIND, hi)
        support = me.support_h * hi
        me.support2 = support * support
        me.inv_h = scalar(1.0) / hi
        sums = Sums()
        sums.rho = scalar(0.0)
        return me, sums

    @wp.func
    def end(c: Context, nb: neighbours(scalar), me: Particle, sums: Sums):
        sigma = kernel_norm(KIND, DIM, me.hi)  # W = sigma f(r/h), docs/physics.md eq. 1
        c.p.density[me.i] = sigma * sums.rho
        c.p.omega[me.i] = scalar(1.0)

    return pass_kernel(
        PairPass(
            "density_fixed_h",
            Context,
            scalar,
            _traversal(scheme),
            init,
            end,
            pair=_pair(scalar, KIND, DIM, False, False, False),
            skip=skip_inactive(scheme, scalar),
        )
    )


@functools.cache
def density_adaptive_h_kernel(scheme, scalar):
    """h_i, rho_i, Omega_i (and the marks, zeta_i) by the Newton solve of the module docstring."""
    KIND, DIM, FAST, MARK, ZETA = scheme.kernel, scheme.dimension, scheme.fast_h, scheme.marks, scheme.zeta
    LIST = scheme.density_list
    Particle, Sums, Context = _particle_i(scalar), _sums(scalar), density_context(scalar)
    traversal = _traversal(scheme)
    # zeta is summed on the pass whose h is kept: the extra final pass, or with fast every pass
    # (the converged one is the last)
    trial_pair = _pair(scalar, KIND, DIM, MARK, ZETA and FAST, True)
    final_pair = _pair(scalar, KIND, DIM, MARK, ZETA, True)
    trial_sweep = sweep_function(trial_pair, traversal)
    final_sweep = sweep_function(final_pair, traversal)
    # with the list (module docstring): the first trial lists, the later ones walk the list
    first_sweep = sweep_function(_recording(trial_pair, LIST), traversal, _wide_centre) if LIST else trial_sweep
    trial_walk = _walk(trial_pair, traversal.periodic) if LIST else trial_sweep
    final_walk = _walk(final_pair, traversal.periodic) if LIST else final_sweep

    def sums_at(sweep):
        @wp.func
        def sums(c: Context, nb: neighbours(scalar), me: Particle):
            """rho_i, sum_j m_j dW_ij/dh_i and the zeta sum at the trial h_i (one pass), with
            W = sigma f(R), dW/dh = -sigma/h (d f + R f'): sigma and 1/h are taken out of the sums."""
            hi = me.hi
            support = me.support_h * hi
            me.support2 = support * support
            me.soft2 = scalar(4.0) * hi * hi
            me.inv_h = scalar(1.0) / hi
            acc = Sums()
            acc.rho = scalar(0.0)
            acc.dwdh = scalar(0.0)
            acc.dphidh = scalar(0.0)
            acc.listed = 0
            acc = sweep(c, nb, me, acc)
            sigma = kernel_norm(KIND, DIM, hi)
            # dphi/dh = -s(R)/h^2 (smoothing.softening_dh_shape)
            return sigma * acc.rho, -sigma * me.inv_h * acc.dwdh, -me.inv_h * me.inv_h * acc.dphidh, acc.listed

        return sums

    trial_sums, final_sums = sums_at(trial_sweep), sums_at(final_sweep)
    first_sums, trial_walk_sums, final_walk_sums = sums_at(first_sweep), sums_at(trial_walk), sums_at(final_walk)

    @wp.func
    def walkable(me: Particle, hi: scalar):
        """The listed candidates hold every j within support h_i (scheme.density_list)."""
        support = me.support_h * hi
        return me.listed <= LIST and support * support <= me.record2

    def listed_or_grid(walk_sums, grid_sums):
        """The sums at me.hi from the list where it holds them, else from the grid."""

        @wp.func
        def sums(c: Context, nb: neighbours(scalar), me: Particle):
            if wp.static(LIST > 0):
                if walkable(me, me.hi):
                    return walk_sums(c, nb, me)
            return grid_sums(c, nb, me)

        return sums

    later_trial_sums, last_sums = (
        listed_or_grid(trial_walk_sums, trial_sums),
        listed_or_grid(final_walk_sums, final_sums),
    )

    @wp.func
    def init(c: Context, i: int, part: int):
        hi = c.p.h[i]
        me = Particle()
        me.i = i
        me.part = part
        me.d = scalar(float(DIM))
        me.hi = hi
        me.support_h = support_factor(KIND, hi)
        return me, Sums()

    @wp.func
    def solve(c: Context, nb: neighbours(scalar), me: Particle, out: Sums):
        """The Newton solve for h_i: out.h, out.iterations and the sums at out.h."""
        mi = c.p.mass[me.i]
        hi = me.hi
        d = me.d
        rho = scalar(0.0)
        sum_dwdh = scalar(0.0)
        sum_dphidh = scalar(0.0)
        it = int(0)
        converged = int(0)
        bracket_lo = c.h_min
        bracket_hi = c.h_max_allowed
        listed = int(0)
        while it < c.max_iterations and converged == 0:
            me.hi = hi
            listing = False
            if wp.static(LIST > 0):
                if it == 0:
                    wide = me.support_h * hi * scalar(DENSITY_LIST_MARGIN)
                    me.listed = LIST + 1  # a box that spans the grid (module docstring) takes no list
                    if scalar(2.0) * wide * nb.cell_width_inv + scalar(2.0) < scalar(nb.min_dim):
                        me.record2 = wide * wide
                        listing = True
                        rho, sum_dwdh, sum_dphidh, listed = first_sums(c, nb, me)
                        me.listed = listed
            if not listing:
                rho, sum_dwdh, sum_dphidh, listed = later_trial_sums(c, nb, me)
            rho_h = mi * wp.pow(c.eta / hi, d)
            f = rho - rho_h
            # Newton on the neighbour number rho h^d / m - eta^d, which increases monotonically
            # with h (its derivative is (h^d/m)(sum dW/dh + d rho/h) >= 0); on f itself a
            # too-large start (f > 0, df/dh < 0) would step away from the root towards f -> 0
            # at h -> infinity.
            if f > scalar(0.0):
                bracket_hi = wp.min(bracket_hi, hi)
            else:
                bracket_lo = wp.max(bracket_lo, hi)
            df = sum_dwdh + d * rho / hi
            h_new = scalar(2.0) * hi
            if df > scalar(0.0):
                h_new = hi - f / df
            # keep each trial within a factor 2 of the last (Newton can overshoot at a surface)
            h_new = wp.clamp(h_new, scalar(0.5) * hi, scalar(2.0) * hi)
            h_new = wp.clamp(h_new, c.h_min, c.h_max_allowed)
            if wp.abs(h_new - hi) < c.tolerance * hi:
                converged = 1
            elif h_new < bracket_lo or h_new > bracket_hi:
                # Newton left the bracket of the root found so far: bisect
                if bracket_hi < c.h_max_allowed and bracket_lo > c.h_min:
                    h_new = scalar(0.5) * (bracket_lo + bracket_hi)
            if wp.static(FAST):
                if converged == 0:
                    hi = h_new
            else:
                hi = h_new
            it += 1
        # density and Omega at the final h (one more pass so that they belong to the same h);
        # with fast, a converged h_i is kept with the rho and Omega just computed at it
        again = True
        if wp.static(FAST):
            again = converged == 0
        if again:
            me.hi = hi
            rho, sum_dwdh, sum_dphidh, listed = last_sums(c, nb, me)
        out.h = hi
        out.iterations = it
        out.rho = rho
        out.dwdh = sum_dwdh
        out.dphidh = sum_dphidh
        return out

    @wp.func
    def end(c: Context, nb: neighbours(scalar), me: Particle, out: Sums):
        i, hi, rho, d = me.i, out.h, out.rho, me.d
        p = c.p
        p.h[i] = hi
        p.density[i] = rho
        p.omega[i] = scalar(1.0) + hi / (d * rho) * out.dwdh
        c.iterations[i] = out.iterations
        if wp.static(ZETA):
            # zeta_i = (dh_i/drho_i) sum_j m_j dphi(r_ij, h_i)/dh_i, dh/drho = -h/(3 rho)
            c.zeta[i] = -hi / (scalar(3.0) * rho) * out.dphidh

    return pass_kernel(
        PairPass(
            "density_adaptive_h", Context, scalar, traversal, init, end, solve=solve, skip=skip_inactive(scheme, scalar)
        )
    )
