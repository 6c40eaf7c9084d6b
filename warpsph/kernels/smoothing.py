"""Smoothing kernel and softened gravity as Warp functions (docs/physics.md eqs. 1-5, 16).

Every function is generic over the scalar type (float32 or float64): literals are written
as ``type(x)(...)`` so that a float64 run never silently drops to float32. Fractions are written
as full-precision decimals: Warp folds a constant expression such as 2.0/3.0 in float32.

Cubic spline (M4), support 2h, with R = r/h:

    W(r, h)  = sigma_d / h^d * f(R)
    f(R)     = 2/3 - R^2 + R^3/2      (0 <= R < 1)
             = (2 - R)^3 / 6          (1 <= R < 2)
             = 0                      (R >= 2)
    sigma_1 = 1,  sigma_2 = 15/(7 pi),  sigma_3 = 3/(2 pi)                      (3-5)
"""

from typing import Any

import warp as wp

from warpsph.config.scheme import SMOOTHING_KERNELS


@wp.func
def kernel_sigma(dim: int, h: Any):
    """sigma_d / h^d, the normalisation of eqs. (3)-(5)."""
    one = type(h)(1.0)
    if dim == 1:
        return one / h
    if dim == 2:
        return type(h)(0.68209261325098) / (h * h)
    return type(h)(0.477464829275686) / (h * h * h)


@wp.func
def spline_f(R: Any):
    """Shape f(R) of the cubic spline, eq. (1)."""
    one = type(R)(1.0)
    two = type(R)(2.0)
    if R < one:
        return type(R)(0.6666666666666666) - R * R + type(R)(0.5) * R * R * R
    if R < two:
        q = two - R
        return q * q * q / type(R)(6.0)
    return type(R)(0.0)


@wp.func
def spline_df(R: Any):
    """df/dR of the cubic spline."""
    one = type(R)(1.0)
    two = type(R)(2.0)
    if R < one:
        return (type(R)(-2.0) + type(R)(1.5) * R) * R
    if R < two:
        q = two - R
        return type(R)(-0.5) * q * q
    return type(R)(0.0)


@wp.func
def spline_df_over_R(R: Any):
    """f'(R)/R, finite at R = 0 (the inner branch has no 1/R), used by the gradient (2)."""
    one = type(R)(1.0)
    two = type(R)(2.0)
    if R < one:
        return type(R)(-2.0) + type(R)(1.5) * R
    if R < two:
        q = two - R
        return type(R)(-0.5) * q * q / R
    return type(R)(0.0)


@wp.func
def kernel_w(r: Any, h: Any, dim: int):
    """W(r, h), eq. (1)."""
    return kernel_sigma(dim, h) * spline_f(r / h)


@wp.func
def kernel_grad_w(dx: Any, r: Any, h: Any, dim: int):
    """grad_i W(|x_i - x_j|, h) for dx = x_i - x_j, eq. (2): sigma_d/h^d * f'(R)/R * dx / h^2."""
    return dx * (kernel_sigma(dim, h) * spline_df_over_R(r / h) / (h * h))


@wp.func
def softened_force(r: Any, h: Any):
    """phi'(r, h) of the M4 kernel's mass distribution, eq. (16); the force per unit G m is phi' x/r.

    Equals 1/r^2 for R >= 2; branches meet at R = 1 (0.6333/h^2) and R = 2 (0.25/h^2).
    """
    R = r / h
    one = type(r)(1.0)
    two = type(r)(2.0)
    if R < one:
        R2 = R * R
        return (type(r)(1.3333333333333333) * R - type(r)(1.2) * R2 * R + type(r)(0.5) * R2 * R2) / (h * h)
    if R < two:
        R2 = R * R
        return (
            type(r)(2.6666666666666665) * R
            - type(r)(3.0) * R2
            + type(r)(1.2) * R2 * R
            - R2 * R2 / type(r)(6.0)
            - one / (type(r)(15.0) * R2)
        ) / (h * h)
    return one / (r * r)


@wp.func
def softened_potential(r: Any, h: Any):
    """phi(r, h) per unit G m, the integral of eq. (16) with phi -> -1/r for R >= 2 (docs/physics.md)."""
    R = r / h
    one = type(r)(1.0)
    two = type(r)(2.0)
    if R < one:
        R2 = R * R
        return (
            type(r)(0.6666666666666666) * R2 - type(r)(0.3) * R2 * R2 + type(r)(0.1) * R2 * R2 * R - type(r)(1.4)
        ) / h
    if R < two:
        R2 = R * R
        return (
            type(r)(1.3333333333333333) * R2
            - R2 * R
            + type(r)(0.3) * R2 * R2
            - R2 * R2 * R / type(r)(30.0)
            - type(r)(1.6)
            + one / (type(r)(15.0) * R)
        ) / h
    return -one / r


@wp.func
def softening_dh_shape(R: Any):
    """s(R) = g(R) + R g'(R) with g(R) = h phi(r, h) (eq. 16 integrated), so that
    dphi(r, h)/dh = -s(R)/h^2 per unit G m. From the two pieces of g:
        R < 1:      s = 2 R^2 - 3/2 R^4 + 3/5 R^5 - 7/5
        1 <= R < 2: s = 4 R^2 - 4 R^3 + 3/2 R^4 - 1/5 R^5 - 8/5    (the 1/(15 R) terms cancel)
    continuous at R = 1 (-3/10) and zero at R = 2 (no softening beyond)."""
    one = type(R)(1.0)
    R2 = R * R
    if R < one:
        return R2 * (type(R)(2.0) + R2 * (type(R)(-1.5) + type(R)(0.6) * R)) - type(R)(1.4)
    if R < type(R)(2.0):
        return R2 * (type(R)(4.0) + R * (type(R)(-4.0) + R * (type(R)(1.5) - type(R)(0.2) * R))) - type(R)(1.6)
    return type(R)(0.0)


@wp.func
def softened_potential_dh(r: Any, h: Any):
    """d phi(r, h) / dh per unit G m (for the adaptive-softening correction, Price & Monaghan 2007):
    phi = g(R)/h with R = r/h, so dphi/dh = -(g(R) + R g'(R)) / h^2 (softening_dh_shape); zero
    for R >= 2."""
    return -softening_dh_shape(r / h) / (h * h)


# --------------------------------------------------------------------------- further kernels
#
# Kernel ids (scene key hydro.kernel): 0 cubic spline M4 (above), 1 quintic spline M6, 2 Wendland
# C2, 3 Wendland C4. All are written W(r, h) = sigma_d / h^d * f(R), R = r/h; the support is 3h
# for the quintic, 2h for the others (Wendland functions with H = 2h, so h plays the role it has
# for the cubic). Normalisations (Dehnen & Aly 2012, MNRAS 425, 1068, Table 1, converted from
# their support radius H to h = H/2; quintic: Morris 1996, Price 2012 eq. 7):
#
#   quintic M6, support 3h:  f = (3-R)^5 - 6 (2-R)^5 + 15 (1-R)^5   (0 <= R < 1)
#                                (3-R)^5 - 6 (2-R)^5               (1 <= R < 2)
#                                (3-R)^5                           (2 <= R < 3)
#                            sigma_1 = 1/120, sigma_2 = 7/(478 pi), sigma_3 = 1/(120 pi)
#   Wendland, s = R/2 < 1:   1-D (Wendland functions psi_{2,1}, psi_{3,2}; not the 2-D/3-D ones)
#                              C2: f = (1-s)^3 (1 + 3s)             sigma_1 = 5/8
#                              C4: f = (1-s)^5 (1 + 5s + 8s^2)      sigma_1 = 3/4
#                            2-D and 3-D (psi_{3,1}, psi_{4,2})
#                              C2: f = (1-s)^4 (1 + 4s)             sigma_2 = 7/(4 pi),  sigma_3 = 21/(16 pi)
#                              C4: f = (1-s)^6 (1 + 6s + 35/3 s^2)  sigma_2 = 9/(4 pi),  sigma_3 = 495/(256 pi)
#
# Kernel id 0 calls the cubic-spline functions above unchanged, so the report's scheme computes
# exactly the same numbers through these entry points.

KERNEL_IDS = {name: kind for name, (kind, _) in SMOOTHING_KERNELS.items()}
SUPPORT_FACTORS = {kind: support for kind, support in SMOOTHING_KERNELS.values()}  # support radius / h


@wp.func
def support_factor(kind: int, x: Any):
    """Support radius in units of h: 3 for the quintic spline, 2 otherwise (typed like x)."""
    if kind == 1:
        return type(x)(3.0)
    return type(x)(2.0)


@wp.func
def kernel_norm(kind: int, dim: int, h: Any):
    """sigma_d / h^d of kernel ``kind``."""
    if kind == 0:
        return kernel_sigma(dim, h)
    c = type(h)(1.0)
    if kind == 1:
        if dim == 1:
            c = type(h)(0.008333333333333333)  # 1/120
        elif dim == 2:
            c = type(h)(0.00466144184787978)  # 7/(478 pi)
        else:
            c = type(h)(0.0026525823848649226)  # 1/(120 pi)
    elif kind == 2:
        if dim == 1:
            c = type(h)(0.625)  # 5/8
        elif dim == 2:
            c = type(h)(0.5570423008216338)  # 7/(4 pi)
        else:
            c = type(h)(0.4177817256162253)  # 21/(16 pi)
    else:
        if dim == 1:
            c = type(h)(0.75)  # 3/4
        elif dim == 2:
            c = type(h)(0.716197243913529)  # 9/(4 pi)
        else:
            c = type(h)(0.6154820064881891)  # 495/(256 pi)
    if dim == 1:
        return c / h
    if dim == 2:
        return c / (h * h)
    return c / (h * h * h)


@wp.func
def kernel_shape(kind: int, dim: int, R: Any):
    """f(R) of kernel ``kind`` (see the table above)."""
    zero = type(R)(0.0)
    one = type(R)(1.0)
    if kind == 0:
        return spline_f(R)
    if kind == 1:
        if R >= type(R)(3.0):
            return zero
        a = type(R)(3.0) - R
        f = a * a * a * a * a
        if R < type(R)(2.0):
            b = type(R)(2.0) - R
            f = f - type(R)(6.0) * b * b * b * b * b
        if R < one:
            c = one - R
            f = f + type(R)(15.0) * c * c * c * c * c
        return f
    s = type(R)(0.5) * R
    if s >= one:
        return zero
    u = one - s
    if kind == 2:
        if dim == 1:
            return u * u * u * (one + type(R)(3.0) * s)
        return u * u * u * u * (one + type(R)(4.0) * s)
    u2 = u * u
    if dim == 1:
        return u2 * u2 * u * (one + type(R)(5.0) * s + type(R)(8.0) * s * s)
    return u2 * u2 * u2 * (one + type(R)(6.0) * s + type(R)(11.666666666666666) * s * s)


@wp.func
def kernel_shape_df_over_R(kind: int, dim: int, R: Any):
    """f'(R)/R of kernel ``kind``, finite at R = 0 (written without 1/R where R can be 0)."""
    zero = type(R)(0.0)
    one = type(R)(1.0)
    if kind == 0:
        return spline_df_over_R(R)
    if kind == 1:
        if R >= type(R)(3.0):
            return zero
        if R < one:
            # f = 66 - 60 R^2 + 30 R^4 - 10 R^5 on the inner branch
            return type(R)(-120.0) + type(R)(120.0) * R * R - type(R)(50.0) * R * R * R
        a = type(R)(3.0) - R
        df = type(R)(-5.0) * a * a * a * a
        if R < type(R)(2.0):
            b = type(R)(2.0) - R
            df = df + type(R)(30.0) * b * b * b * b
        return df / R
    s = type(R)(0.5) * R
    if s >= one:
        return zero
    u = one - s
    # with R = 2s: f'(R)/R = (df/ds) / (4 s), each df/ds carries a factor s
    if kind == 2:
        if dim == 1:
            return type(R)(-3.0) * u * u
        return type(R)(-5.0) * u * u * u
    u2 = u * u
    if dim == 1:
        return type(R)(-3.5) * u2 * u2 * (one + type(R)(4.0) * s)
    return type(R)(-4.666666666666667) * u2 * u2 * u * (one + type(R)(5.0) * s)


@wp.func
def kernel_shape_df(kind: int, dim: int, R: Any):
    """df/dR of kernel ``kind``."""
    if kind == 0:
        return spline_df(R)
    return kernel_shape_df_over_R(kind, dim, R) * R


@wp.func
def kernel_w_k(kind: int, r: Any, h: Any, dim: int):
    """W(r, h) of kernel ``kind`` (kind 0: eq. 1)."""
    if kind == 0:
        return kernel_w(r, h, dim)
    return kernel_norm(kind, dim, h) * kernel_shape(kind, dim, r / h)


@wp.func
def kernel_grad_w_k(kind: int, dx: Any, r: Any, h: Any, dim: int):
    """grad_i W(|x_i - x_j|, h) of kernel ``kind`` for dx = x_i - x_j."""
    if kind == 0:
        return kernel_grad_w(dx, r, h, dim)
    return dx * (kernel_norm(kind, dim, h) * kernel_shape_df_over_R(kind, dim, r / h) / (h * h))
