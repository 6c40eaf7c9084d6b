"""kernels/pairs/pass_kernel.py: a pass written as init / pair / end only meets every pair once.

A neighbour-count pass (the smallest pass there is) is built with PairPass on real scenes and
compared with a brute-force count over all pairs: within support h_i in a periodic box (the
density and gradient passes' traversal, minimum images), and within support max(h_i, h_j) with
the reach bound and the h levels of 3-D adaptive h (the force, limiter and pair-kick passes'
traversal); the same counts for any number of split launches; skipped particles untouched.
"""

import functools

import numpy as np
import pytest
import warp as wp
from conftest import SCENES

from warpsph import Simulation, load_scene
from warpsph.kernels.pairs.pass_kernel import PairPass, Traversal, inactive, never, pass_kernel
from warpsph.kernels.pairs.structs import fill, neighbours, particles


@functools.cache
def count_context(scalar):
    @wp.struct
    class CountContext:
        p: particles(scalar)
        count: wp.array(dtype=wp.int32)  # out: the pairs i meets

    return CountContext


@functools.cache
def count_me(scalar):
    @wp.struct
    class CountParticle:
        i: int
        hi: scalar
        support_h: scalar

    return CountParticle


@functools.cache
def count_kernel(traversal: Traversal, scalar, skip_inactive: bool):
    Context, Me = count_context(scalar), count_me(scalar)
    PAIR = traversal.pair_support

    @wp.func
    def init(c: Context, i: int, part: int):
        me = Me()
        me.i = i
        me.hi = c.p.h[i]
        me.support_h = scalar(2.0)  # the cubic spline's
        return me, int(0)

    @wp.func
    def pair(c: Context, me: Me, acc: int, j: int, dx: wp.types.vector(3, scalar), hj: scalar):
        h = me.hi
        if wp.static(PAIR):
            h = wp.max(me.hi, hj)
        s = me.support_h * h
        if j != me.i and wp.dot(dx, dx) < s * s:
            acc += 1
        return acc

    @wp.func
    def end(c: Context, nb: neighbours(scalar), me: Me, acc: int):
        c.count[me.i] = acc

    skip = inactive(scalar) if skip_inactive else never
    return pass_kernel(PairPass("test_count", Context, scalar, traversal, init, end, pair=pair, skip=skip))


def brute_force(x, h, period, pair_support):
    """For each i, the j != i within support h_i (or support max(h_i, h_j)), minimum images."""
    out = np.zeros(len(x), dtype=np.int64)
    for start in range(0, len(x), 256):
        dx = x[start : start + 256, None, :] - x[None, :, :]
        for a in range(3):
            if period[a] > 0:
                dx[..., a] -= period[a] * np.floor(dx[..., a] / period[a] + 0.5)
        r2 = np.sum(dx * dx, axis=-1)
        hi = h[start : start + 256, None]
        s = 2.0 * (np.maximum(hi, h[None, :]) if pair_support else hi)
        inside = r2 < s * s
        rows = np.arange(inside.shape[0])
        inside[rows, start + rows] = False
        out[start : start + 256] = inside.sum(axis=1)
    return out


CASES = {
    # periodic box, support h_i (the density pass's traversal)
    "sod_best": (SCENES / "sod_best.yaml", {}, False),
    # open, 3-D adaptive h with the reach bound and h levels, support max(h_i, h_j)
    "evrard": (SCENES / "evrard.yaml", {"initial.particles": 1000}, True),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_pass_meets_every_pair_once(case):
    path, overrides, pair_support = CASES[case]
    sim = Simulation(load_scene(path, overrides))
    model, st = sim.model, sim.state
    model.rhs(st.Y, st.F)  # grid, h, reach and h levels of the current state
    scheme, s, n = model.scheme, st.scalar, st.count
    traversal = Traversal.of(scheme, pair_support=pair_support)
    if pair_support:
        assert traversal.reach and traversal.levels > 0, "the case must exercise the reach bound and the h levels"
    else:
        assert traversal.periodic, "the case must exercise the minimum image"
    nb = model.neighbour_struct()
    p = model.pair_contexts(st.Y)[0].p
    expected = brute_force(
        st.points.numpy().astype(np.float64),
        st.smoothing_length.numpy().astype(np.float64),
        scheme.period,
        pair_support,
    )
    assert expected.min() > 0
    kernel = count_kernel(traversal, s, False)
    for parts in (1, 3):
        count = wp.full(n, -1, dtype=wp.int32, device=model.device)
        ctx = fill(count_context(s), p=p, count=count)
        for part in range(parts):
            wp.launch(kernel, dim=n, inputs=[part, parts, n, nb, ctx], device=model.device)
        np.testing.assert_array_equal(count.numpy(), expected, err_msg=f"{parts} part(s)")
    # the skip of individual time steps: an inactive particle keeps what it had
    active = np.zeros(n, dtype=st.active.numpy().dtype)
    active[::3] = 1
    st.active.assign(active)
    count = wp.full(n, -1, dtype=wp.int32, device=model.device)
    wp.launch(
        count_kernel(traversal, s, True),
        dim=n,
        inputs=[0, 1, n, nb, fill(count_context(s), p=p, count=count)],
        device=model.device,
    )
    got = count.numpy()
    np.testing.assert_array_equal(got[active != 0], expected[active != 0])
    assert np.all(got[active == 0] == -1)
