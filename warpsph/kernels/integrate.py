"""Row-wise update kernels used by the integrators (state rows Y, derivative rows F); one
thread per particle row.

Columns: 0-2 position, 3-5 velocity, 6 internal energy (see hydro.py).
"""

from typing import Any

import warp as wp

from . import instantiate


@wp.kernel
def linear_combination(
    Y0: wp.array2d(dtype=Any),
    dt: wp.array(dtype=Any),
    dt_scale: Any,
    K0: wp.array2d(dtype=Any),
    K1: wp.array2d(dtype=Any),
    K2: wp.array2d(dtype=Any),
    K3: wp.array2d(dtype=Any),
    K4: wp.array2d(dtype=Any),
    K5: wp.array2d(dtype=Any),
    K6: wp.array2d(dtype=Any),
    c0: Any,
    c1: Any,
    c2: Any,
    c3: Any,
    c4: Any,
    c5: Any,
    c6: Any,
    Yout: wp.array2d(dtype=Any),
):
    """Yout = Y0 + (dt_scale dt[0]) * sum_s c_s K_s over all 7 columns (a Runge-Kutta stage).

    dt lives on the device so that a captured graph can be replayed with a new step size.
    Yout may alias Y0. Unused stages are passed with c_s = 0.
    """
    i = wp.tid()
    step = dt_scale * dt[0]
    for k in range(7):
        s = c0 * K0[i, k] + c1 * K1[i, k] + c2 * K2[i, k] + c3 * K3[i, k]
        s += c4 * K4[i, k] + c5 * K5[i, k] + c6 * K6[i, k]
        Yout[i, k] = Y0[i, k] + step * s


@wp.kernel
def kick(
    Y: wp.array2d(dtype=Any),
    F: wp.array2d(dtype=Any),
    dt: wp.array(dtype=Any),
    dt_scale: Any,
    Yout: wp.array2d(dtype=Any),
):
    """Velocity and energy update Yout[3:7] = Y[3:7] + dt_scale dt[0] F[3:7]; positions copied
    (leapfrog K)."""
    i = wp.tid()
    step = dt_scale * dt[0]
    for k in range(3):
        Yout[i, k] = Y[i, k]
    for k in range(3, 7):
        Yout[i, k] = Y[i, k] + step * F[i, k]


@wp.kernel
def drift(Y: wp.array2d(dtype=Any), dt: wp.array(dtype=Any)):
    """Position update x += dt[0] v in place (leapfrog D)."""
    i = wp.tid()
    for k in range(3):
        Y[i, k] = Y[i, k] + dt[0] * Y[i, k + 3]


@wp.kernel
def copy_rows(src: wp.array2d(dtype=Any), dst: wp.array2d(dtype=Any)):
    """dst = src (state buffers keep their addresses, so captured graphs stay valid)."""
    i = wp.tid()
    for k in range(7):
        dst[i, k] = src[i, k]


instantiate(globals())
