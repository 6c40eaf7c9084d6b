"""The cubic-spline kernel and the softened gravity functions, evaluated through Warp.

Each check compares the Warp functions with an independent numerical operation (quadrature,
finite differences, the analytic limit) at float64, where the expected agreement follows from the
step size of that operation (stated at each assertion).
"""

import numpy as np
import pytest
import warp as wp

from warpsph.kernels.smoothing import (
    kernel_grad_w,
    kernel_norm,
    kernel_shape,
    kernel_shape_df,
    kernel_w,
    softened_force,
    softened_potential,
    softened_potential_dh,
)


@wp.func
def density_pass_dw_dh(kind: int, r: wp.float64, h: wp.float64, dim: int):
    """dW/dh = -sigma_d / h^(d+1) (d f(R) + R f'(R)) (Price 2012, eq. 29), written from the shape
    functions as the density pass (kernels/pairs/density.py) sums it."""
    R = r / h
    return (
        -kernel_norm(kind, dim, h)
        / h
        * (wp.float64(float(dim)) * kernel_shape(kind, dim, R) + R * kernel_shape_df(kind, dim, R))
    )


@wp.kernel
def _eval(
    r: wp.array(dtype=wp.float64),
    h: wp.float64,
    dim: int,
    w: wp.array(dtype=wp.float64),
    dwdh: wp.array(dtype=wp.float64),
    grad: wp.array(dtype=wp.float64),
    force: wp.array(dtype=wp.float64),
    pot: wp.array(dtype=wp.float64),
    dpot: wp.array(dtype=wp.float64),
):
    i = wp.tid()
    ri = r[i]
    w[i] = kernel_w(ri, h, dim)
    dwdh[i] = density_pass_dw_dh(0, ri, h, dim)
    g = kernel_grad_w(wp.vec3d(ri, wp.float64(0.0), wp.float64(0.0)), ri, h, dim)
    grad[i] = g[0]
    force[i] = softened_force(ri, h)
    pot[i] = softened_potential(ri, h)
    dpot[i] = softened_potential_dh(ri, h)


def evaluate(r, h=1.0, dim=3):
    r = np.asarray(r, dtype=np.float64)
    outs = [wp.zeros(len(r), dtype=wp.float64) for _ in range(6)]
    wp.launch(_eval, dim=len(r), inputs=[wp.array(r, dtype=wp.float64), wp.float64(h), dim], outputs=outs, device="cpu")
    names = ("w", "dwdh", "grad", "force", "pot", "dpot")
    return {k: o.numpy() for k, o in zip(names, outs)}


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_kernel_normalised(dim):
    """integral of W dV = 1: midpoint rule in r with 200 000 cells on [0, 2h]; the integrand is
    C^2 except at R = 1, 2, so the quadrature error is O(dr^2) ~ 1e-10."""
    h = 0.7
    n = 200_000
    dr = 2 * h / n
    r = (np.arange(n) + 0.5) * dr
    w = evaluate(r, h, dim)["w"]
    shell = {1: 2.0, 2: 2 * np.pi * r, 3: 4 * np.pi * r**2}[dim]
    assert np.sum(w * shell) * dr == pytest.approx(1.0, abs=1e-8)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_kernel_continuous_at_branch_points(dim):
    """W and dW/dr are continuous at R = 1 and R = 2: the one-sided values at R = 1 +- 1e-9 differ
    by O(1e-9) times the next derivative (bounded by 3 sigma_d / h^3)."""
    h = 1.3
    for R in (1.0, 2.0):
        eps = 1e-9
        v = evaluate([(R - eps) * h, (R + eps) * h], h, dim)
        assert abs(v["w"][0] - v["w"][1]) < 1e-8
        assert abs(v["grad"][0] - v["grad"][1]) < 1e-8
    # beyond the support everything vanishes
    v = evaluate([2.0 * h, 2.5 * h], h, dim)
    assert np.all(v["w"] == 0.0) and np.all(v["grad"] == 0.0)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_gradient_is_finite_difference_of_w(dim):
    """grad W along x equals the central difference of W(r): error O(dr^2 W''') ~ 1e-12 for dr = 1e-6."""
    h = 0.9
    r = np.linspace(0.01, 1.99, 397) * h
    dr = 1e-6
    v = evaluate(r, h, dim)
    fd = (evaluate(r + dr, h, dim)["w"] - evaluate(r - dr, h, dim)["w"]) / (2 * dr)
    assert np.allclose(v["grad"], fd, rtol=0, atol=1e-7 * np.abs(fd).max())
    # r = 0: the inner branch has no 1/r, so the gradient is exactly zero
    assert evaluate([0.0], h, dim)["grad"][0] == 0.0


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_dw_dh_is_finite_difference(dim):
    r = np.linspace(0.0, 2.2, 221)
    h, dh = 1.1, 1e-6
    fd = (evaluate(r, h + dh, dim)["w"] - evaluate(r, h - dh, dim)["w"]) / (2 * dh)
    assert np.allclose(evaluate(r, h, dim)["dwdh"], fd, atol=1e-7)


def test_softened_gravity_matches_newton_beyond_2h():
    """phi' = 1/r^2 and phi = -1/r exactly for R >= 2 (docs/physics.md eq. 16)."""
    r = np.array([2.0, 2.5, 7.0, 100.0])
    v = evaluate(r, 1.0)
    assert np.allclose(v["force"], 1 / r**2, rtol=1e-15)
    assert np.allclose(v["pot"], -1 / r, rtol=1e-15)
    assert np.all(v["dpot"] == 0.0)


def test_softened_force_is_derivative_of_potential():
    """phi' = d phi / dr (central differences, error ~ dr^2 = 1e-12), and both are continuous at
    R = 1 (0.6333/h^2) and R = 2 (0.25/h^2)."""
    h = 1.7
    r = np.linspace(0.05, 3.0, 300) * h
    dr = 1e-6
    fd = (evaluate(r + dr, h)["pot"] - evaluate(r - dr, h)["pot"]) / (2 * dr)
    assert np.allclose(evaluate(r, h)["force"], fd, atol=1e-8)
    at = evaluate([h * (1 - 1e-12), h * (1 + 1e-12), 2 * h * (1 - 1e-12), 2 * h * (1 + 1e-12)], h)
    assert at["force"][0] * h**2 == pytest.approx(19 / 30, rel=1e-9)  # 0.6333
    assert at["force"][1] * h**2 == pytest.approx(19 / 30, rel=1e-9)
    assert at["force"][2] * h**2 == pytest.approx(0.25, rel=1e-9)
    assert at["force"][3] * h**2 == pytest.approx(0.25, rel=1e-9)
    assert at["pot"][0] == pytest.approx(at["pot"][1], rel=1e-9)
    assert at["pot"][2] == pytest.approx(at["pot"][3], rel=1e-9)


def test_softened_potential_is_the_kernel_mass_distribution():
    """phi is the potential of a unit mass spread as W(r, h): Gauss' law gives
    phi'(r) = M(<r)/r^2 with M(<r) = integral of 4 pi s^2 W(s) ds (quadrature error ~1e-9)."""
    h = 1.0
    n = 100_000
    s = (np.arange(n) + 0.5) * (2.2 / n)
    m_enc = np.cumsum(4 * np.pi * s**2 * evaluate(s, h, 3)["w"]) * (2.2 / n)
    r = s[::1000]
    assert np.allclose(evaluate(r, h)["force"] * r**2, m_enc[::1000], atol=1e-4)


def test_potential_h_derivative_is_finite_difference():
    r = np.linspace(0.0, 2.5, 126)
    h, dh = 1.0, 1e-6
    fd = (evaluate(r, h + dh)["pot"] - evaluate(r, h - dh)["pot"]) / (2 * dh)
    assert np.allclose(evaluate(r, h)["dpot"], fd, atol=1e-8)


# --------------------------------------------------------------------------- further kernels
# quintic spline (support 3h), Wendland C2 / C4 (support 2h; 1-D forms differ from 2-D/3-D),
# through the generic entry points with a kernel id (warpsph.kernels.smoothing.KERNEL_IDS)

from warpsph.kernels.smoothing import KERNEL_IDS, SUPPORT_FACTORS, kernel_grad_w_k, kernel_w_k  # noqa: E402


@wp.kernel
def _eval_k(
    kind: int,
    r: wp.array(dtype=wp.float64),
    h: wp.float64,
    dim: int,
    w: wp.array(dtype=wp.float64),
    grad: wp.array(dtype=wp.float64),
    dwdh: wp.array(dtype=wp.float64),
):
    i = wp.tid()
    ri = r[i]
    w[i] = kernel_w_k(kind, ri, h, dim)
    g = kernel_grad_w_k(kind, wp.vec3d(ri, wp.float64(0.0), wp.float64(0.0)), ri, h, dim)
    grad[i] = g[0]
    dwdh[i] = density_pass_dw_dh(kind, ri, h, dim)


def evaluate_k(name, r, h=1.0, dim=3):
    r = np.asarray(r, dtype=np.float64)
    outs = [wp.zeros(len(r), dtype=wp.float64) for _ in range(3)]
    wp.launch(
        _eval_k,
        dim=len(r),
        inputs=[KERNEL_IDS[name], wp.array(r, dtype=wp.float64), wp.float64(h), dim],
        outputs=outs,
        device="cpu",
    )
    return dict(zip(("w", "grad", "dwdh"), (o.numpy() for o in outs)))


NEW_KERNELS = ["quintic_spline", "wendland_c2", "wendland_c4"]


@pytest.mark.parametrize("name", NEW_KERNELS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_new_kernel_normalised(name, dim):
    """integral of W dV = 1 over the support (midpoint rule, 200 000 cells: error O(dr^2) ~ 1e-10)."""
    h = 0.7
    q = SUPPORT_FACTORS[KERNEL_IDS[name]]
    n = 200_000
    dr = q * h / n
    r = (np.arange(n) + 0.5) * dr
    w = evaluate_k(name, r, h, dim)["w"]
    shell = {1: 2.0, 2: 2 * np.pi * r, 3: 4 * np.pi * r**2}[dim]
    assert np.sum(w * shell) * dr == pytest.approx(1.0, abs=1e-8)


@pytest.mark.parametrize("name", NEW_KERNELS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_new_kernel_continuous_and_compact(name, dim):
    """W and dW/dr continuous at every branch point (the quintic's R = 1, 2, 3; the Wendland
    functions' R = 2), zero at and beyond the support, W'(0) = 0 and W decreasing."""
    h = 1.3
    q = SUPPORT_FACTORS[KERNEL_IDS[name]]
    eps = 1e-9
    for R in [1.0, 2.0, 3.0] if name == "quintic_spline" else [2.0]:
        v = evaluate_k(name, [(R - eps) * h, (R + eps) * h], h, dim)
        assert abs(v["w"][0] - v["w"][1]) < 1e-8
        assert abs(v["grad"][0] - v["grad"][1]) < 1e-8
    v = evaluate_k(name, [q * h, (q + 0.5) * h], h, dim)
    assert np.all(v["w"] == 0.0) and np.all(v["grad"] == 0.0)
    r = np.linspace(0.0, q * h, 301)
    v = evaluate_k(name, r, h, dim)
    assert v["grad"][0] == 0.0 and np.all(np.diff(v["w"]) <= 0.0) and v["w"][0] > 0.0


@pytest.mark.parametrize("name", NEW_KERNELS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_new_kernel_gradient_and_dh_are_finite_differences(name, dim):
    """grad W = dW/dr and dW/dh by central differences (error ~ 1e-12 relative for steps 1e-6)."""
    h = 0.9
    q = SUPPORT_FACTORS[KERNEL_IDS[name]]
    r = np.linspace(0.01, q - 0.01, 397) * h
    d = 1e-6
    v = evaluate_k(name, r, h, dim)
    fd = (evaluate_k(name, r + d, h, dim)["w"] - evaluate_k(name, r - d, h, dim)["w"]) / (2 * d)
    assert np.allclose(v["grad"], fd, rtol=0, atol=1e-7 * np.abs(fd).max())
    fd_h = (evaluate_k(name, r, h + d, dim)["w"] - evaluate_k(name, r, h - d, dim)["w"]) / (2 * d)
    assert np.allclose(v["dwdh"], fd_h, rtol=0, atol=1e-7 * np.abs(fd_h).max())


def test_wendland_one_dimensional_forms_differ_from_3d():
    """The 1-D Wendland functions are psi_{2,1} = (1-s)^3 (1+3s) and psi_{3,2}; the 3-D ones
    (1-s)^4 (1+4s) and psi_{4,2} normalised in 1-D would not integrate to 1 (checked above), and
    the shapes themselves differ: compare W(r)/W(0) at s = 1/2 with the closed forms."""
    s = 0.5
    for name, f1, f3 in [
        ("wendland_c2", (1 - s) ** 3 * (1 + 3 * s), (1 - s) ** 4 * (1 + 4 * s)),
        ("wendland_c4", (1 - s) ** 5 * (1 + 5 * s + 8 * s * s), (1 - s) ** 6 * (1 + 6 * s + 35 / 3 * s * s)),
    ]:
        w1 = evaluate_k(name, [0.0, 2 * s], 1.0, 1)["w"]
        w3 = evaluate_k(name, [0.0, 2 * s], 1.0, 3)["w"]
        assert w1[1] / w1[0] == pytest.approx(f1, rel=1e-12)
        assert w3[1] / w3[0] == pytest.approx(f3, rel=1e-12)


def test_cubic_through_kernel_id_is_bit_identical():
    """Kernel id 0 goes through the cubic-spline functions unchanged (the report's scheme)."""
    r = np.linspace(0.0, 2.2, 111)
    for dim in (1, 2, 3):
        a = evaluate(r, 1.1, dim)
        b = evaluate_k("cubic_spline", r, 1.1, dim)
        assert (
            np.array_equal(a["w"], b["w"])
            and np.array_equal(a["grad"], b["grad"])
            and np.array_equal(a["dwdh"], b["dwdh"])
        )
