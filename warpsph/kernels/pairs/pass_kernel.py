"""A pair pass is init / pair / end: the kernel around them is generated here, once for every pass.

A pass (density, gradients, forces, the limiter, the pair kicks) is described by a
:class:`PairPass`; :func:`pass_kernel` turns it into the Warp kernel

    kernel(part, parts, count, nb, c)
        i = the particle of this thread, in cell order (split_index: the same i for any parts)
        if skip(c, i): return                      e.g. inactive under individual time steps
        me, acc = init(c, i, part)                 particle i's values, the sums' start
        acc = sweep(c, nb, me, acc)                the query of i, then pair(...) over its candidates
        end(c, nb, me, acc)                        i's outputs

``sweep`` is :func:`sweep_function` of the pass's pair function: the first query (``Traversal``:
support h_i, or support max(h_i, h_j) out to h_max / reach_i / i's h level) and the
neighbour_loop.py traversal (cell order, h levels, periodic box). A pass whose pair phase is more
than one sweep (the adaptive-h solve, several trial h) gives ``solve`` instead, a function of the
same signature built from sweep_function's sweeps; a pass that needs a second sweep after the
first (the limiter's wake-up) calls one from its ``end``.

``centre(me) -> (i, h_i, support / h)`` tells the query where particle i is; by default
``me.i, me.hi, me.support_h``. Every context struct has the particle fields as ``c.p``.
The hooks are inlined into the kernel (Warp functions), so the compiled code does the
operations of a kernel written out by hand, in the same order.
"""

import functools
from dataclasses import dataclass
from typing import Any

import warp as wp

from ..split import split_index
from .neighbour_loop import neighbour_loop
from .structs import NO_ADJOINT, neighbours


@dataclass(frozen=True)
class Traversal:
    """Which candidates a sweep of particle i takes, fixed when its kernel is generated."""

    #: candidates (and the threads' order): the grid's cell-ordered copies, else the particles
    #: themselves in the plain grid's order
    cell_ordered: bool = True
    #: the pairs interact within support max(h_i, h_j) (h_j read per candidate; the first query
    #: reaches support h_max, or support reach_i, or i's h level); else within support h_i
    pair_support: bool = False
    reach: bool = False
    levels: int = 0
    periodic: bool = False

    @classmethod
    def of(cls, scheme, pair_support: bool, cell_ordered: bool = True) -> "Traversal":
        """The traversal of ``scheme`` (scheme.HydroScheme); reach and h levels only where the
        pairs reach max(h_i, h_j)."""
        return cls(
            cell_ordered=cell_ordered,
            pair_support=pair_support,
            reach=pair_support and scheme.reach,
            levels=scheme.levels if pair_support else 0,
            periodic=scheme.periodic,
        )


@wp.func
def default_centre(me: Any):
    return me.i, me.hi, me.support_h


def query_function(traversal: Traversal):
    """``query(nb, i, h_i, support_h) -> (radius, reach_i, level_i)``: i's first query."""
    PAIR, REACH, LEVELS = traversal.pair_support, traversal.reach, traversal.levels

    @wp.func
    def query(nb: Any, i: int, hi: Any, support_h: Any):
        reach_i = hi
        level_i = int(0)
        if wp.static(not PAIR):
            radius = support_h * hi
        else:
            radius = support_h * wp.max(hi, nb.reduced[nb.h_max_slot])
            if wp.static(REACH):
                reach_i = nb.reach[i]
                radius = support_h * reach_i
            if wp.static(LEVELS > 0):
                level_i = nb.level_of[i]
                radius = support_h * wp.min(reach_i, nb.level_cap[level_i])
        return radius, reach_i, level_i

    return query


def sweep_function(pair, traversal: Traversal, centre=default_centre):
    """``sweep(c, nb, me, acc) -> acc``: the first query of particle i (at centre(me)) and the
    fold of ``pair`` over its candidates (neighbour_loop.py)."""
    query = query_function(traversal)
    loop = neighbour_loop(
        pair,
        cell_ordered=traversal.cell_ordered,
        levels=traversal.levels,
        periodic=traversal.periodic,
        with_h=traversal.pair_support,
    )

    @wp.func
    def sweep(c: Any, nb: Any, me: Any, acc: Any):
        i, hi, support_h = wp.static(centre)(me)
        p = c.p
        radius, reach_i, level_i = query(nb, i, hi, support_h)
        return loop(p, nb, c, me, acc, i, p.points[i], hi, radius, reach_i, level_i, support_h)

    return sweep


@wp.func
def never(c: Any, i: int):
    return False


@functools.cache
def inactive(scalar):
    """Individual time steps: an inactive particle keeps its last evaluation."""

    @wp.func
    def skip(c: Any, i: int):
        return c.p.active[i] == scalar(0.0)

    return skip


def skip_inactive(scheme, scalar):
    """The skip of a pass that evaluates only the active particles under individual time steps."""
    return inactive(scalar) if scheme.individual else never


@dataclass(frozen=True)
class PairPass:
    """One pass over the pairs (module docstring): its hooks and how it traverses."""

    name: str  # the kernel's name (a C++ identifier): its Warp module is pair_pass__<name>_<hash>
    context: Any  # the struct type of c
    scalar: Any
    traversal: Traversal
    init: Any  # wp.func (c, i, part) -> (me, acc)
    end: Any  # wp.func (c, nb, me, acc)
    pair: Any = None  # wp.func (c, me, acc, j, dx, h_j) -> acc, folded by one sweep
    solve: Any = None  # or wp.func (c, nb, me, acc) -> acc, in place of the one sweep
    skip: Any = never  # wp.func (c, i) -> bool: i is not evaluated (see inactive(scalar))
    centre: Any = default_centre


def pass_kernel(spec: PairPass):
    """The Warp kernel of ``spec`` (module docstring), its own module (``module="unique"``)."""
    CELL = spec.traversal.cell_ordered
    skip, init, end = spec.skip, spec.init, spec.end
    body = spec.solve if spec.solve is not None else sweep_function(spec.pair, spec.traversal, spec.centre)
    Neighbours, Context = neighbours(spec.scalar), spec.context

    def pair_pass(part: int, parts: int, count: int, nb: Neighbours, c: Context):
        i = split_index(wp.tid(), part, parts)
        if i >= count:
            return
        # cell order: neighbouring threads share neighbours in cache
        if wp.static(CELL):
            i = nb.order[i]
        else:
            i = wp.hash_grid_point_id(nb.plain_grid, i)
        if wp.static(skip)(c, i):
            return
        me, acc = wp.static(init)(c, i, part)
        acc = wp.static(body)(c, nb, me, acc)
        wp.static(end)(c, nb, me, acc)

    return wp.kernel(pair_pass, name=f"pair_pass__{spec.name}", module="unique", module_options=NO_ADJOINT)
