"""Hash-grid neighbour sums against O(N^2) brute force, in 1-D and 3-D.

The kernels and the references evaluate the same floating-point expressions pair by pair, only
in another order, so they agree to summation round-off: relative 1e-12 in float64.
"""

import numpy as np
import pytest
from helpers import evaluate, force_model

from benchmarks.baseline_numpy import lab_tube_initial, rhs_dense

RTOL = 1e-12


def cubic_w_3d(r, h):
    R = r / h
    f = np.where(R < 1, 2 / 3 - R**2 + 0.5 * R**3, np.where(R < 2, (2 - R) ** 3 / 6, 0.0))
    return 3 / (2 * np.pi * h**3) * f


def cubic_grad_3d(dx, r, h):
    R = r / h
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(R < 1, -2 + 1.5 * R, np.where(R < 2, -0.5 * (2 - R) ** 2 / np.where(R > 0, R, 1), 0.0))
    return (3 / (2 * np.pi * h**3) * f / h**2)[..., None] * dx


def brute_force_3d(x, v, m, e, h, gamma=1.4, alpha=1.0, beta=2.0, eps=0.1):
    """eqs. (6), (7), (9)-(12), (14) summed over all pairs, adiabatic c in Pi (the scene default)."""
    dx = x[:, None, :] - x[None, :, :]
    r = np.linalg.norm(dx, axis=2)
    rho = np.sum(m[None, :] * cubic_w_3d(r, h), axis=1)
    p = (gamma - 1) * rho * e
    c = np.sqrt(gamma * (gamma - 1) * e)
    P = p / rho**2
    vij = v[:, None, :] - v[None, :, :]
    vdotx = np.sum(vij * dx, axis=2)
    phi = h * vdotx / (r**2 + (eps * h) ** 2)
    visc = np.where(
        vdotx < 0,
        (-alpha * 0.5 * (c[:, None] + c[None, :]) * phi + beta * phi**2) / (0.5 * (rho[:, None] + rho[None, :])),
        0.0,
    )
    coef = m[None, :] * (P[:, None] + P[None, :] + visc)
    np.fill_diagonal(coef, 0.0)
    g = cubic_grad_3d(dx, r, h)
    acc = -np.sum(coef[..., None] * g, axis=1)
    dedt = 0.5 * np.sum(coef * np.sum(vij * g, axis=2), axis=1)
    return acc, dedt, rho, p


def test_lab_tube_rhs_equals_dense_reference():
    """1-D: the report's equations on the lab tube, with a random velocity field so that the
    viscosity is active, against the dense numpy reference (benchmarks/baseline_numpy.py)."""
    x, v, e, m = lab_tube_initial(400)
    rng = np.random.default_rng(1)
    v = rng.normal(0.0, 0.3, len(x))
    e = e * (1 + 0.1 * rng.random(len(x)))
    pos = np.zeros((len(x), 3))
    pos[:, 0] = x
    vel = np.zeros((len(x), 3))
    vel[:, 0] = v
    model, state = force_model(pos, vel, np.full(len(x), m), e, 0.01, 1)
    F, rho, p = evaluate(model, state)
    dvdt, dedt, rho_ref, p_ref = rhs_dense(x, v, e, m, 0.01)
    assert np.allclose(rho, rho_ref, rtol=RTOL, atol=0)
    assert np.allclose(p, p_ref, rtol=RTOL, atol=0)
    scale = np.abs(dvdt).max()
    assert np.allclose(F[:, 3], dvdt, rtol=0, atol=RTOL * scale * 10)
    assert np.allclose(F[:, 6], dedt, rtol=0, atol=RTOL * np.abs(dedt).max() * 10)
    assert np.all(F[:, 4:6] == 0.0)
    assert np.array_equal(F[:, 0], v)


@pytest.mark.parametrize("far", [False, True])
def test_3d_sums_equal_brute_force(far):
    """3-D cloud centred at negative coordinates; with ``far`` some particles are moved 50
    support radii outside the box the grid was fitted to (the grid wraps and must still find
    every neighbour)."""
    rng = np.random.default_rng(7)
    n = 600
    x = rng.uniform(-3.0, -1.0, (n, 3))
    v = rng.normal(0.0, 1.0, (n, 3))
    e = rng.uniform(1.0, 2.0, n)
    m = rng.uniform(0.5, 1.5, n) / n
    h = 0.25
    model, state = force_model(
        x, v, m, e, h, 3, {"hydro.viscosity.beta": 2.0, "hydro.viscosity.sound_speed": "adiabatic"}
    )
    if far:
        x = x.copy()
        x[:40] += np.array([50 * 2 * h, -30 * 2 * h, 0.0])
        x[40:50] = x[50:60]  # a cluster of displaced copies next to other particles
        Y = state.Y.numpy()
        Y[:, :3] = x
        state.Y.assign(Y)  # grid dims stay those fitted to the original box
    F, rho, p = evaluate(model, state)
    acc, dedt, rho_ref, p_ref = brute_force_3d(x, v, m, e, h)
    assert np.allclose(rho, rho_ref, rtol=RTOL)
    assert np.allclose(F[:, 3:6], acc, rtol=0, atol=RTOL * 10 * np.abs(acc).max())
    assert np.allclose(F[:, 6], dedt, rtol=0, atol=RTOL * 10 * np.abs(dedt).max())


def test_coincident_particles_are_finite():
    """r = 0 between distinct particles: the kernel gradient and the viscosity are 0 there."""
    x = np.zeros((4, 3))
    x[2:, 0] = [0.005, 0.005]
    model, state = force_model(x, np.zeros((4, 3)), np.full(4, 0.01), np.ones(4), 0.01, 1)
    F, rho, p = evaluate(model, state)
    assert np.all(np.isfinite(F)) and np.all(np.isfinite(rho))
    assert F[0, 3] == pytest.approx(F[1, 3], abs=0)


def test_cell_ordered_copy_keeps_the_candidate_order():
    """NeighbourGrid.build copies the positions into the grid's cell order and buckets the
    copies into a second grid of the same dims and cell: that grid must keep the copies in
    place (its own cell order is the identity), so a query visits the same particles in the
    same order as a query of the first grid (the pair sums are unchanged), negative and
    far-outside coordinates included."""
    import warp as wp

    from warpsph.model.neighbours import NeighbourGrid

    rng = np.random.default_rng(11)
    x = rng.uniform(-3.0, 1.0, (3000, 3))
    x[:30] += 40.0  # outside the fitted box: wrapped cells
    grid = NeighbourGrid(len(x), 3, "cpu", wp.float64)
    grid.fit(x[30:], 0.3)
    points = wp.array(x, dtype=wp.vec3d)
    grid.build(points)
    order = grid.order.numpy()
    assert np.array_equal(np.sort(order), np.arange(len(x)))
    assert np.array_equal(grid.sorted_points.numpy(), x[order])

    @wp.kernel
    def point_ids(grid_id: wp.uint64, out: wp.array(dtype=int)):
        k = wp.tid()
        out[k] = wp.hash_grid_point_id(grid_id, k)

    ids = wp.zeros(len(x), dtype=int)
    wp.launch(point_ids, dim=len(x), inputs=[grid.sorted_id, ids])
    assert np.array_equal(ids.numpy(), np.arange(len(x)))
