"""Device reductions: deterministic chunked min / max / sum into one slot of a small array.

Each of ``n_chunks`` threads folds a contiguous chunk serially, then one thread folds the chunk
results: the order of operations is fixed, so results are bitwise reproducible on any device.
The per-step host read is one small array of these slots (time step, error norm, flags).
"""

from typing import Any

import warp as wp

from . import instantiate

# the fold of a reduction (reduction.Reducer.min / max / sum); one kernel serves all three, so
# the reducer's launches of a step share one module
OP_MIN = wp.constant(0)
OP_MAX = wp.constant(1)
OP_SUM = wp.constant(2)


@wp.func
def fold(op: int, a: Any, b: Any):
    """a and b folded by ``op`` (OP_MIN, OP_MAX, OP_SUM)."""
    if op == OP_MIN:
        return wp.min(a, b)
    if op == OP_MAX:
        return wp.max(a, b)
    return a + b


@wp.kernel
def reduce_chunks(values: wp.array(dtype=Any), n: int, chunk: int, op: int, partial: wp.array(dtype=Any)):
    c = wp.tid()
    start = c * chunk
    end = wp.min(start + chunk, n)
    acc = values[start]
    for k in range(start + 1, end):
        acc = fold(op, acc, values[k])
    partial[c] = acc


@wp.kernel
def reduce_final(partial: wp.array(dtype=Any), n_chunks: int, op: int, out: wp.array(dtype=Any), slot: int):
    acc = partial[0]
    for k in range(1, n_chunks):
        acc = fold(op, acc, partial[k])
    out[slot] = acc


@wp.kernel
def courant_time_step(
    h: wp.array(dtype=Any),
    sound_speed: wp.array(dtype=Any),
    viscous_phi_max: wp.array(dtype=Any),
    F: wp.array2d(dtype=Any),
    alpha: Any,
    beta: Any,
    c_courant: Any,
    c_force: Any,
    dt_out: wp.array(dtype=Any),
):
    """Per-particle step limit (Monaghan 1992; docs/physics.md "Time step"):

    dt_cfl   = C_cour h_i / (c_i + 1.2 (alpha c_i + beta max_j |phi_ij|))   (adiabatic c_i)
    dt_force = C_force sqrt(h_i / |a_i|)
    """
    i = wp.tid()
    hi = h[i]
    ci = sound_speed[i]
    denom = ci + type(hi)(1.2) * (alpha * ci + beta * viscous_phi_max[i])
    big = type(hi)(1.0e30)
    dt = big
    if denom > type(hi)(0.0):
        dt = c_courant * hi / denom
    a2 = F[i, 3] * F[i, 3] + F[i, 4] * F[i, 4] + F[i, 5] * F[i, 5]
    if a2 > type(hi)(0.0):
        dt = wp.min(dt, c_force * wp.sqrt(hi / wp.sqrt(a2)))
    dt_out[i] = dt


@wp.kernel
def error_ratio_sq(
    E: wp.array2d(dtype=Any),
    Y0: wp.array2d(dtype=Any),
    Y1: wp.array2d(dtype=Any),
    dt: wp.array(dtype=Any),
    dt_scale: Any,
    rtol: Any,
    atol: Any,
    dim: int,
    out: wp.array(dtype=Any),
):
    """sum over the active components of particle i of (h E / (atol + rtol max(|y0|, |y1|)))^2.

    with h = dt_scale dt[0]. E is the embedded error combination sum_s (b_s - bhat_s) K_s; active components are the
    first `dim` positions and velocities and the energy, as in scipy's RMS norm over its state vector.
    """
    i = wp.tid()
    step = dt_scale * dt[0]
    acc = type(dt_scale)(0.0)
    for k in range(7):
        active = (k < dim) or (k >= 3 and k < 3 + dim) or (k == 6)
        if active:
            scale = atol + rtol * wp.max(wp.abs(Y0[i, k]), wp.abs(Y1[i, k]))
            q = step * E[i, k] / scale
            acc += q * q
    out[i] = acc


@wp.kernel
def state_flags(
    Y: wp.array2d(dtype=Any),
    density: wp.array(dtype=Any),
    pressure: wp.array(dtype=Any),
    out: wp.array(dtype=Any),
):
    """1 where particle i holds a non-finite position, velocity, energy, density or pressure, or a
    negative internal energy; else 0. Used to stop a run at the first bad state."""
    i = wp.tid()
    bad = int(0)
    for k in range(7):
        if not wp.isfinite(Y[i, k]):
            bad = 1
    if not wp.isfinite(density[i]) or not wp.isfinite(pressure[i]):
        bad = 1
    if Y[i, 6] < type(density[i])(0.0):
        bad = 1
    out[i] = type(density[i])(float(bad))


instantiate(globals())
