"""Gas-dynamics kernels besides the pair loops (those are generated per scheme, kernels/pairs):
the equation of state, the cell-order copies, the neighbour reach and h levels, the viscosity
switches' once-per-step updates (one kernel per switch, terms.ViscositySwitch picks it by its
scheme.ViscositySwitchKind) and the periodic wrap.

The state of particle i is the row Y[i] = (x, y, z, vx, vy, vz, e); its time derivative is the
row F[i] = (vx, vy, vz, ax, ay, az, de/dt). Generic over float32/float64 (see smoothing.py).
"""

from typing import Any

import warp as wp

from . import instantiate


@wp.kernel
def gather_cell_order(
    grid: wp.uint64, points: wp.array(dtype=Any), order: wp.array(dtype=wp.int32), sorted_points: wp.array(dtype=Any)
):
    """order[k] = the k-th particle in the grid's cell order; sorted_points[k] its position."""
    k = wp.tid()
    i = wp.hash_grid_point_id(grid, k)
    order[k] = i
    sorted_points[k] = points[i]


@wp.kernel
def gather_values(order: wp.array(dtype=wp.int32), src: wp.array(dtype=Any), dst: wp.array(dtype=Any)):
    """dst[k] = src[order[k]]."""
    k = wp.tid()
    dst[k] = src[order[k]]


@wp.kernel
def positions_from_state(Y: wp.array2d(dtype=Any), points: wp.array(dtype=Any)):
    """Copy x, y, z of Y into the contiguous vec3 array that the hash grid is built from."""
    i = wp.tid()
    points[i] = type(points[i])(Y[i, 0], Y[i, 1], Y[i, 2])


@wp.kernel
def ideal_gas_eos(
    Y: wp.array2d(dtype=Any),
    density: wp.array(dtype=Any),
    gamma: Any,
    pressure: wp.array(dtype=Any),
    sound_speed: wp.array(dtype=Any),
    p_over_rho2: wp.array(dtype=Any),
):
    """p = (gamma - 1) rho e, eq. (7); adiabatic sound speed c = sqrt(gamma (gamma - 1) e);
    P = p / rho^2, the pressure term of eqs. (9) and (14)."""
    i = wp.tid()
    e = Y[i, 6]
    rho = density[i]
    gm1 = gamma - type(gamma)(1.0)
    p = gm1 * rho * e
    pressure[i] = p
    sound_speed[i] = wp.sqrt(gamma * gm1 * e)
    p_over_rho2[i] = p / (rho * rho)


@wp.kernel
def morris_monaghan_update(
    dt: wp.array(dtype=Any),
    dt_stride: int,
    div_v: wp.array(dtype=Any),
    sound_speed: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    alpha_min: Any,
    alpha_max: Any,
    decay: Any,
    alpha: wp.array(dtype=Any),
    div_old: wp.array(dtype=Any),
):
    """Advance particle i's viscosity coefficient over its step dt[i * dt_stride]: the step dt[0]
    just taken (stride 0, once per step), or with individual time steps (stride 1) the step dt[i]
    that ended at this substep (0 for a particle whose step goes on, whose alpha then stays).

    Morris & Monaghan (1997) with the bounded source of Rosswog et al. (2000):
        d alpha/dt = -(alpha - alpha_min)/tau + S (alpha_max - alpha),  S = max(-div v, 0),
        tau = h / (decay c); integrated exactly over dt with S and tau frozen (stays inside
        [alpha_min, alpha_max] for any dt).
    div_old takes the current div v (kept for the checkpoint, as with Cullen & Dehnen's)."""
    i = wp.tid()
    step = dt[i * dt_stride]
    a = alpha[i]
    zero = type(a)(0.0)
    div = div_v[i]
    hi = h[i]
    if step > zero:
        inv_tau = decay * sound_speed[i] / hi
        S = wp.max(-div, zero)
        b = inv_tau + S
        if b > zero:
            a_eq = (alpha_min * inv_tau + S * alpha_max) / b
            a = a_eq + (a - a_eq) * wp.exp(-b * step)
    alpha[i] = a
    div_old[i] = div


@wp.kernel
def cullen_dehnen_update(
    dt: wp.array(dtype=Any),
    dt_stride: int,
    div_v: wp.array(dtype=Any),
    limiter: wp.array(dtype=Any),
    v_signal: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    alpha_min: Any,
    alpha_max: Any,
    decay: Any,
    support: Any,
    alpha: wp.array(dtype=Any),
    div_old: wp.array(dtype=Any),
):
    """Advance particle i's viscosity coefficient over its step dt[i * dt_stride] (as
    morris_monaghan_update) with Cullen & Dehnen (2010, eqs. 13-16): A = limiter
    max(-d(div v)/dt, 0) with d(div v)/dt the change of div v over the step,
    alpha_loc = alpha_max H^2 A / (v_sig^2 + H^2 A) (at least alpha_min) with H = support h,
    CD10's smoothing length (the support radius); alpha = alpha_loc if alpha < alpha_loc, else it
    decays towards alpha_loc as exp(-dt/tau), tau = H / (decay v_sig) (CD10: H / (2 l v_sig),
    l = 0.05, so decay = 0.1).
    div_old takes the current div v for the next step (with individual steps, div v of i's last
    evaluation: unchanged while i is inactive)."""
    i = wp.tid()
    step = dt[i * dt_stride]
    a = alpha[i]
    zero = type(a)(0.0)
    div = div_v[i]
    hi = h[i]
    if step > zero:
        A = limiter[i] * wp.max(-(div - div_old[i]) / step, zero)
        vs = v_signal[i]
        H = support * hi  # CD10's h is the kernel's support radius
        hA = H * H * A
        a_loc = zero
        if vs * vs + hA > zero:
            a_loc = alpha_max * hA / (vs * vs + hA)
        a_loc = wp.max(a_loc, alpha_min)
        if a < a_loc:
            a = a_loc
        else:
            a = a_loc + (a - a_loc) * wp.exp(-step * decay * vs / H)
    alpha[i] = a
    div_old[i] = div


@wp.kernel
def bin_max_h(
    points: wp.array(dtype=Any), h: wp.array(dtype=Any), inv_cell: Any, n_bins: int, bin_h: wp.array(dtype=Any)
):
    """bin_h[b] = max h_i over the particles in bin b = floor(x_i / cell) mod n_bins (1-D; bin_h
    zeroed before). The max of floats is exact in any order, so the result is deterministic."""
    i = wp.tid()
    b = int(wp.floor(points[i][0] * inv_cell)) % n_bins
    if b < 0:
        b += n_bins
    wp.atomic_max(bin_h, b, h[i])


@wp.kernel
def neighbour_reach(
    points: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    reduced: wp.array(dtype=Any),
    h_max_slot: int,
    cell: Any,
    n_bins: int,
    support: Any,
    bin_h: wp.array(dtype=Any),
    reach: wp.array(dtype=Any),
):
    """reach_i >= h_j for every j with |x_i - x_j| < support h_j, and >= h_i (1-D).

    Pair terms vanish unless r_ij < support max(h_i, h_j), so a gather over r < support reach_i
    finds every interacting j: j lies in a bin whose largest h, hb, is >= h_j, at a distance
    d <= r_ij < support h_j <= support hb from x_i, and every such bin raises reach_i to hb. The
    pair loops then query support reach_i instead of support h_max (far fewer candidates where h
    varies by a large factor, as across a contact); the terms summed, and their order, are the
    same. Bins wrap modulo n_bins like the hash grid's cells: with cell x n_bins = the period of a
    periodic box the wrap is the box's; otherwise it only merges distant bins (a larger bound).
    """
    i = wp.tid()
    x = points[i][0]
    hi = h[i]
    radius = support * reduced[h_max_slot]
    k0 = int(wp.floor((x - radius) / cell))
    k1 = int(wp.floor((x + radius) / cell))
    if k1 - k0 >= n_bins:
        k1 = k0 + n_bins - 1
    out = hi
    zero = type(hi)(0.0)
    for k in range(k0, k1 + 1):
        b = k % n_bins
        if b < 0:
            b += n_bins
        lo = type(hi)(float(k)) * cell
        d = wp.max(zero, wp.max(lo - x, x - (lo + cell)))
        hb = bin_h[b]
        if d < support * hb:
            out = wp.max(out, hb)
    reach[i] = out


@wp.kernel
def reach_combine(h: wp.array(dtype=Any), reach_parts: wp.array2d(dtype=Any), parts: int, reach: wp.array(dtype=Any)):
    """reach_i = max(h_i, max over the parts' rows of marks): at least the largest h_j of any j
    whose support contains x_i, so every pair with r_ij < support max(h_i, h_j) lies within
    support reach_i. The marks are set by the density passes (kernels/pairs/density.py, scheme.marks), each
    thread part into its own row: Warp's CPU atomics are not atomic across host threads, so no
    two parts write one row; on a GPU (one part) the atomic max is exact in any order."""
    i = wp.tid()
    r = h[i]
    for p in range(parts):
        r = wp.max(r, reach_parts[p, i])
    reach[i] = r


@wp.kernel
def h_levels(h: wp.array(dtype=Any), level_cap: wp.array(dtype=Any), n_levels: int, level: wp.array(dtype=wp.int32)):
    """level_i = the first l with h_i <= cap_l (the last level takes every larger h)."""
    i = wp.tid()
    hi = h[i]
    l = int(0)
    while l < n_levels - 1 and hi > level_cap[l]:
        l += 1
    level[i] = l


@wp.kernel
def active_groups(active: wp.array(dtype=Any), group: wp.array(dtype=wp.int32)):
    """group_i = 1 for an active particle, else 0 (the grouped build of the active grids,
    neighbours.LevelGrids)."""
    i = wp.tid()
    g = int(0)
    if active[i] != type(active[i])(0.0):
        g = 1
    group[i] = g


@wp.kernel
def fill_values(dst: wp.array(dtype=Any), value: Any):
    i = wp.tid()
    dst[i] = value


@wp.kernel
def fill_from_slot(dst: wp.array(dtype=Any), slots: wp.array(dtype=Any), slot: int):
    """dst_i = slots[slot] (a reduced value, e.g. h_max, without a host copy)."""
    i = wp.tid()
    dst[i] = slots[slot]


@wp.kernel
def wrap_positions(Y: wp.array2d(dtype=Any), box_lo: Any, period: Any):
    """Put each periodic coordinate back into [box_lo_a, box_lo_a + period_a) (after a drift);
    axes with period_a = 0 are open and left alone."""
    i = wp.tid()
    for a in range(3):
        p = period[a]
        if p > type(p)(0.0):
            x = Y[i, a] - box_lo[a]
            Y[i, a] = box_lo[a] + (x - p * wp.floor(x / p))


instantiate(globals(), vectors=("points", "sorted_points"))
