"""Self-gravity with cubic-spline softening (docs/physics.md eqs. 15-16): the exact pair interaction
shared by the direct sum and the tree walk (kernels/tree.py), the direct-sum kernel and zeta.

Gather form: thread i loops over all j != i and adds only to its own row of F, so forces are
antisymmetric pair by pair (the softening phi' is averaged over h_i and h_j) and total momentum
is conserved to round-off. O(N^2): exact, the reference for the tree and used for small N.

The Price & Monaghan (2007) adaptive-softening correction only involves pairs closer than
2 max(h_i, h_j). It lives in :func:`pair_near`, the function that evaluates a close pair exactly:
the direct sum calls it for every pair, the tree walk for every pair inside an opened leaf, and
the tree's opening test guarantees that every pair within 2 max(h_i, h_j) is such a pair (a
node is never approximated while the particle is within 2 max(h) of its bounding box). So both
methods apply the correction to exactly the same pairs, with no extra neighbour pass.

A fixed softening (``gravity.softening: <epsilon>``) is a generated option of the kernels: the one
softening length takes the place of h_i and h_j in every pair, and there is no correction.
"""

import functools
from typing import Any

import warp as wp

from . import concrete_type, instantiate
from .pairs.structs import NO_ADJOINT, vector_type
from .smoothing import kernel_grad_w, softened_force, softened_potential, softened_potential_dh
from .split import split_index


@wp.func
def pair_is_near(r2: Any, hi: Any, hj: Any):
    """True when r < 2 max(h_i, h_j): the pair feels the softening (and the correction)."""
    hmax = wp.max(hi, hj)
    return r2 < type(hi)(4.0) * hmax * hmax


@wp.func
def pair_newton(dx: Any, r2: Any, mj: Any):
    """Acceleration and potential (per unit G) on i from j beyond both supports: phi' = 1/r^2,
    phi = -1/r (grad W = 0 there, so no correction). dx = x_i - x_j."""
    inv_r = type(r2)(1.0) / wp.sqrt(r2)
    return -(mj * inv_r * inv_r * inv_r) * dx, -mj * inv_r


@wp.func
def pair_near(dx: Any, r2: Any, hi: Any, hj: Any, mj: Any, zi: Any, zj: Any, correction: int):
    """Acceleration and potential (per unit G) on i from j within 2 max(h_i, h_j), exactly:

        a   = -m_j [phi'(r, h_i) + phi'(r, h_j)]/2 x_ij / r_ij                             (15)
              - m_j/2 [zi grad W(h_i) + zj grad W(h_j)]                      (if correction)
        pot = m_j [phi(r, h_i) + phi(r, h_j)] / 2

    dx = x_i - x_j, zi = zeta_i/Omega_i, zj = zeta_j/Omega_j. x_ij / r_ij is taken as 0 at r = 0.
    The direct sum and the tree walk both call this (and :func:`pair_newton` for the far pairs),
    so a pair evaluated exactly by the tree is the direct sum's term (same expressions).
    ``correction`` is a constant at every call (the callers' generated option, 0 or 1), so the
    compiler folds its branch away.
    """
    zero = type(hi)(0.0)
    half = type(hi)(0.5)
    r = wp.sqrt(r2)
    pot = half * mj * (softened_potential(r, hi) + softened_potential(r, hj))
    acc = type(dx)(zero, zero, zero)
    if r > zero:
        fr = half * (softened_force(r, hi) + softened_force(r, hj))
        acc = -(mj * fr / r) * dx
    if correction != 0:
        acc = acc - (half * mj) * (zi * kernel_grad_w(dx, r, hi, 3) + zj * kernel_grad_w(dx, r, hj, 3))
    return acc, pot


@wp.func
def zeta_pair(r: Any, hi: Any, mj: Any):
    """One pair's term of sum_j m_j dphi(r_ij, h_i)/dh_i (0 for r >= 2 h_i)."""
    return mj * softened_potential_dh(r, hi)


@wp.kernel
def gravity_zeta(
    part: int,
    parts: int,
    count: int,
    grid: wp.uint64,
    points: wp.array(dtype=Any),
    mass: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    density: wp.array(dtype=Any),
    zeta: wp.array(dtype=Any),
):
    """zeta_i = (dh_i/drho_i) sum_j m_j dphi(r_ij, h_i)/dh_i, dh/drho = -h/(3 rho)
    (Price & Monaghan 2007), for the adaptive-softening correction. Only pairs with r < 2 h_i
    contribute (dphi/dh = 0 beyond the kernel support)."""
    i = split_index(wp.tid(), part, parts)
    if i >= count:
        return
    i = wp.hash_grid_point_id(grid, i)  # cell order: neighbouring threads share neighbours in cache
    xi = points[i]
    hi = h[i]
    support = type(hi)(2.0) * hi
    s = type(hi)(0.0)
    query = wp.hash_grid_query(grid, xi, support)
    j = int(0)
    while wp.hash_grid_query_next(query, j):
        r = wp.length(xi - points[j])
        if r < support and j != i:
            s += zeta_pair(r, hi, mass[j])
    zeta[i] = -hi / (type(hi)(3.0) * density[i]) * s


def softening_variant(correction: bool, fixed: bool) -> str:
    """Name of a gravity kernel set's softening option: ``corrected`` (adaptive softening with the
    Price & Monaghan 2007 correction), ``plain`` (adaptive, without it) or ``fixed`` (one
    softening length for every pair, never corrected)."""
    if fixed and correction:
        raise ValueError("a fixed softening has no adaptive-softening correction")
    return "fixed" if fixed else ("corrected" if correction else "plain")


@functools.cache
def direct_gravity_kernel(correction: bool, scalar, fixed: bool = False):
    """The direct-sum kernel ``gravity_direct`` in precision ``scalar``, with the Price & Monaghan
    (2007) adaptive-softening correction (``correction``: adaptive h) or without it, or with a
    fixed softening (``fixed``: every pair softened by the kernel argument ``softening`` in place
    of h_i and h_j), constants of the generated code (``wp.static``); its own Warp module, named
    by them, forward only."""
    CORRECTION = bool(correction)
    FIXED = bool(fixed)
    CORRECTION_CODE = 1 if CORRECTION else 0  # pair_near's argument
    module = f"warpsph.kernels.gravity.direct_{scalar.__name__}_{softening_variant(CORRECTION, FIXED)}"
    wp.set_module_options(NO_ADJOINT, module=module)

    @wp.kernel(module=module)
    def gravity_direct(
        part: int,
        parts: int,
        count: int,
        points: wp.array(dtype=Any),
        mass: wp.array(dtype=Any),
        h: wp.array(dtype=Any),
        omega: wp.array(dtype=Any),
        zeta: wp.array(dtype=Any),
        G: Any,
        softening: Any,
        n: int,
        active: wp.array(dtype=Any),
        F: wp.array2d(dtype=Any),
        potential: wp.array(dtype=Any),
    ):
        """Add the softened gravitational acceleration of particle i to F[i, 3:6]:

            a_i = -(G/2) sum_j m_j [phi'(r, h_i) + phi'(r, h_j)] x_ij / r_ij                    (15)
                - (G/2) sum_j m_j [zeta_i/Omega_i grad W(h_i) + zeta_j/Omega_j grad W(h_j)]     (with the correction)

        and write the potential per unit mass, potential_i = (G/2) sum_j m_j [phi(r,h_i) + phi(r,h_j)],
        so that E_grav = 1/2 sum_i m_i potential_i (pair by pair: :func:`pair_near`, :func:`pair_newton`).
        With a fixed softening, h_i = h_j = ``softening`` for every pair (unused otherwise).
        """
        i = split_index(wp.tid(), part, parts)
        if i >= count:
            return
        if active[i] == type(G)(0.0):
            return  # individual time steps: only the active particles are targets
        xi = points[i]
        hi = h[i]
        if wp.static(FIXED):
            hi = softening
        zero = type(G)(0.0)
        acc = type(xi)(zero, zero, zero)
        pot = zero
        zi = zero
        if wp.static(CORRECTION):
            zi = zeta[i] / omega[i]
        one = type(G)(1.0)
        for j in range(n):
            if j != i:
                dx = xi - points[j]
                r2 = wp.dot(dx, dx)
                hj = h[j]
                if wp.static(FIXED):
                    hj = softening
                mj = mass[j]
                if pair_is_near(r2, hi, hj):
                    zj = zero
                    if wp.static(CORRECTION):
                        zj = zeta[j] / omega[j]
                    a, p = pair_near(dx, r2, hi, hj, mj, zi, zj, CORRECTION_CODE)
                    acc += a
                    pot += p
                else:
                    # pair_newton, written out: most pairs take this branch
                    inv_r = one / wp.sqrt(r2)
                    pot -= mj * inv_r
                    acc -= (mj * inv_r * inv_r * inv_r) * dx
        F[i, 3] = F[i, 3] + G * acc[0]
        F[i, 4] = F[i, 4] + G * acc[1]
        F[i, 5] = F[i, 5] + G * acc[2]
        potential[i] = G * pot

    wp.overload(gravity_direct, [concrete_type(a, scalar, vector_type(scalar)) for a in gravity_direct.adj.args])
    return gravity_direct


instantiate(globals())
