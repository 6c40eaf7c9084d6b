"""Gas-dynamics kernels: summation density, equation of state, pressure + viscosity forces.

Gather form throughout: thread i reads its neighbours and writes only particle i, so there are
no atomics and the result does not depend on thread order. Every pair loop tests r < 2h itself,
because ``wp.hash_grid_query`` returns all candidates from the neighbouring cells.

The state of particle i is the row Y[i] = (x, y, z, vx, vy, vz, e); its time derivative is the
row F[i] = (vx, vy, vz, ax, ay, az, de/dt). Generic over float32/float64 (see smoothing.py).
"""

from typing import Any

import warp as wp

from . import instantiate
from .split import split_index

from .smoothing import (
    softening_dh_shape,
    kernel_shape_df,
    kernel_grad_w_k,
    kernel_norm,
    kernel_shape,
    kernel_shape_df_over_R,
    kernel_w_k,
    min_image,
    support_factor,
)


@wp.kernel
def gather_cell_order(grid: wp.uint64, points: wp.array(dtype=Any), order: wp.array(dtype=wp.int32), sorted_points: wp.array(dtype=Any)):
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
def density_fixed_h(
    part: int,
    parts: int,
    count: int,
    grid: wp.uint64,
    points: wp.array(dtype=Any),
    sorted_points: wp.array(dtype=Any),
    order: wp.array(dtype=wp.int32),
    mass: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    dim: int,
    kind: int,
    period: Any,
    density: wp.array(dtype=Any),
    omega: wp.array(dtype=Any),
):
    """Summation density rho_i = sum_j m_j W(r_ij, h_i), eq. (6), self term included; Omega_i = 1.

    ``kind`` is the kernel id (smoothing.KERNEL_IDS; 0 = the cubic spline of eq. 1), ``period``
    the periodic box's length along each axis (a 3-vector, 0 = open; separations are minimum images).
    ``grid`` is the cell-ordered grid (neighbours.NeighbourGrid): candidates k are read from
    ``sorted_points`` (contiguous per cell), j = order[k] indexes everything else."""
    i = split_index(wp.tid(), part, parts)
    if i >= count:
        return
    i = order[i]  # cell order: neighbouring threads share neighbours in cache
    xi = points[i]
    hi = h[i]
    support = support_factor(kind, hi) * hi
    sigma = kernel_norm(kind, dim, hi)  # W = sigma f(r/h), eq. (1)
    inv_h = type(hi)(1.0) / hi
    rho = type(hi)(0.0)
    query = wp.hash_grid_query(grid, xi, support)
    k = int(0)
    while wp.hash_grid_query_next(query, k):
        dx = min_image(xi - sorted_points[k], period)
        r2 = wp.dot(dx, dx)
        if r2 < support * support:  # squared: no square root for the candidates outside
            rho += mass[order[k]] * kernel_shape(kind, dim, wp.sqrt(r2) * inv_h)
    density[i] = sigma * rho
    omega[i] = type(hi)(1.0)


@wp.func
def density_sums(
    grid: wp.uint64,
    sorted_points: wp.array(dtype=Any),
    order: wp.array(dtype=wp.int32),
    mass: wp.array(dtype=Any),
    xi: Any,
    hi: Any,
    dim: int,
    kind: int,
    period: Any,
    mark: int,
    part: int,
    reach_parts: wp.array2d(dtype=Any),
    want_zeta: int,
    i: int,
):
    """rho_i = sum_j m_j W(r_ij, h_i) and sum_j m_j dW_ij/dh_i at the trial h_i (one pass), with
    W = sigma f(R), dW/dh = -sigma/h (d f + R f'): sigma and 1/h are taken out of the sums.

    want_zeta = 1 (self-gravity with adaptive softening) also returns
    sum_{j != i} m_j dphi(r_ij, h_i)/dh_i, the sum in zeta_i (Price & Monaghan 2007; the cubic
    spline softening, whose support 2 h_i lies inside every kernel's support), from the same pairs.

    mark = 1 also raises reach_parts[part, j] to h_i for every j inside the support (see
    reach_combine): over all passes the row then holds, for each j, at least the largest final
    h_i whose support contains x_j."""
    support = support_factor(kind, hi) * hi
    support2 = support * support  # candidates are tested on r^2: no square root outside
    soft2 = type(hi)(4.0) * hi * hi  # the gravitational softening's support (2 h_i)
    inv_h = type(hi)(1.0) / hi
    rho = type(hi)(0.0)
    sum_dwdh = type(hi)(0.0)
    sum_dphidh = type(hi)(0.0)
    query = wp.hash_grid_query(grid, xi, support)
    k = int(0)
    # W = sigma f(R), dW/dh = -sigma/h (d f + R f'): sigma and 1/h taken out of the sums
    d = type(hi)(float(dim))
    while wp.hash_grid_query_next(query, k):
        dx = min_image(xi - sorted_points[k], period)
        r2 = wp.dot(dx, dx)
        if r2 < support2:
            j = order[k]
            r = wp.sqrt(r2)
            R = r * inv_h
            f = kernel_shape(kind, dim, R)
            rho += mass[j] * f
            sum_dwdh += mass[j] * (d * f + R * kernel_shape_df(kind, dim, R))
            if mark != 0:
                wp.atomic_max(reach_parts, part, j, hi)
            if want_zeta != 0 and r2 < soft2 and j != i:
                sum_dphidh += mass[j] * softening_dh_shape(r * inv_h)
    sigma = kernel_norm(kind, dim, hi)
    rho = sigma * rho
    sum_dwdh = -sigma * inv_h * sum_dwdh
    # dphi/dh = -s(R)/h^2 (smoothing.softening_dh_shape)
    return rho, sum_dwdh, -inv_h * inv_h * sum_dphidh


@wp.kernel
def density_adaptive_h(
    part: int,
    parts: int,
    count: int,
    grid: wp.uint64,
    points: wp.array(dtype=Any),
    sorted_points: wp.array(dtype=Any),
    order: wp.array(dtype=wp.int32),
    mass: wp.array(dtype=Any),
    eta: Any,
    h_min: Any,
    h_max_allowed: Any,
    tolerance: Any,
    max_iterations: int,
    dim: int,
    kind: int,
    period: Any,
    fast: int,
    mark: int,
    reach_parts: wp.array2d(dtype=Any),
    want_zeta: int,
    h: wp.array(dtype=Any),
    density: wp.array(dtype=Any),
    omega: wp.array(dtype=Any),
    iterations: wp.array(dtype=int),
    zeta: wp.array(dtype=Any),
):
    """Solve h_i = eta (m_i/rho_i)^(1/d) together with rho_i = sum_j m_j W(r_ij, h_i).

    Newton-Raphson for the root of f(h) = rho(h) - m_i (eta/h)^d (Price 2012, sec. 3.3), stepping
    on the monotonic neighbour number rho h^d / m_i (so a too-large start converges too), started
    from the previous h_i, each trial step limited to a factor 2, bisection inside the bracket of
    the root when Newton leaves it. On exit
    Omega_i = 1 + h_i/(d rho_i) sum_j m_j dW_ij/dh (the grad-h term, Price 2012 eq. 30).
    The query radius grows with the trial h, so the grid's cell size only affects speed.
    fast = 1 (hydro.smoothing.fast): a converged h_i keeps the rho, Omega of its own pass
    instead of one more pass at the new h.
    """
    i = split_index(wp.tid(), part, parts)
    if i >= count:
        return
    i = order[i]  # cell order: neighbouring threads share neighbours in cache
    xi = points[i]
    mi = mass[i]
    hi = h[i]
    d = type(hi)(float(dim))
    one = type(hi)(1.0)
    rho = type(hi)(0.0)
    sum_dwdh = type(hi)(0.0)
    sum_dphidh = type(hi)(0.0)
    it = int(0)
    converged = int(0)
    bracket_lo = h_min
    bracket_hi = h_max_allowed
    # zeta (want_zeta) is summed on the pass whose h is kept: the extra final pass, or with fast
    # every pass (the converged one is the last)
    zeta_each_pass = want_zeta * fast
    while it < max_iterations and converged == 0:
        rho, sum_dwdh, sum_dphidh = density_sums(grid, sorted_points, order, mass, xi, hi, dim, kind, period, mark, part, reach_parts, zeta_each_pass, i)
        rho_h = mi * wp.pow(eta / hi, d)
        f = rho - rho_h
        # Newton on the neighbour number rho h^d / m - eta^d, which increases monotonically with h
        # (its derivative is (h^d/m)(sum dW/dh + d rho/h) >= 0); on f itself a too-large start
        # (f > 0, df/dh < 0) would step away from the root towards f -> 0 at h -> infinity.
        if f > type(hi)(0.0):
            bracket_hi = wp.min(bracket_hi, hi)
        else:
            bracket_lo = wp.max(bracket_lo, hi)
        df = sum_dwdh + d * rho / hi
        h_new = type(hi)(2.0) * hi
        if df > type(hi)(0.0):
            h_new = hi - f / df
        # keep each trial within a factor 2 of the last (Newton can overshoot at a surface)
        h_new = wp.clamp(h_new, type(hi)(0.5) * hi, type(hi)(2.0) * hi)
        h_new = wp.clamp(h_new, h_min, h_max_allowed)
        if wp.abs(h_new - hi) < tolerance * hi:
            converged = 1
        elif h_new < bracket_lo or h_new > bracket_hi:
            # Newton left the bracket of the root found so far: bisect
            if bracket_hi < h_max_allowed and bracket_lo > h_min:
                h_new = type(hi)(0.5) * (bracket_lo + bracket_hi)
        if converged == 0 or fast == 0:
            hi = h_new
        it += 1
    # density and Omega at the final h (one more pass so that they belong to the same h); with
    # fast, a converged h_i is kept with the rho and Omega just computed at it (no extra pass)
    if converged == 0 or fast == 0:
        rho, sum_dwdh, sum_dphidh = density_sums(grid, sorted_points, order, mass, xi, hi, dim, kind, period, mark, part, reach_parts, want_zeta, i)
    h[i] = hi
    density[i] = rho
    omega[i] = one + hi / (d * rho) * sum_dwdh
    iterations[i] = it
    if want_zeta != 0:
        # zeta_i = (dh_i/drho_i) sum_j m_j dphi(r_ij, h_i)/dh_i, dh/drho = -h/(3 rho)
        zeta[i] = -hi / (type(hi)(3.0) * rho) * sum_dphidh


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
def hydro_forces(
    part: int,
    parts: int,
    count: int,
    grid: wp.uint64,
    points: wp.array(dtype=Any),
    sorted_points: wp.array(dtype=Any),
    sorted_h: wp.array(dtype=Any),
    order: wp.array(dtype=wp.int32),
    Y: wp.array2d(dtype=Any),
    mass: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    density: wp.array(dtype=Any),
    p_over_rho2: wp.array(dtype=Any),
    sound_speed: wp.array(dtype=Any),
    omega: wp.array(dtype=Any),
    h_max: wp.array(dtype=Any),
    h_max_slot: int,
    alpha: Any,
    beta: Any,
    visc_eps: Any,
    visc_c_factor: Any,
    grad_h: int,
    dim: int,
    kind: int,
    period: Any,
    form: int,
    alpha_particle: wp.array(dtype=Any),
    use_alpha_particle: int,
    balsara: wp.array(dtype=Any),
    use_balsara: int,
    pressure: wp.array(dtype=Any),
    alpha_u: Any,
    cond_signal: int,
    reach: wp.array(dtype=Any),
    use_reach: int,
    level_grids: wp.array(dtype=wp.uint64),
    level_cap: wp.array(dtype=Any),
    n_levels: int,
    level_of: wp.array(dtype=wp.int32),
    want_div: int,
    F: wp.array2d(dtype=Any),
    signal: wp.array(dtype=Any),
    div_v: wp.array(dtype=Any),
    v_signal: wp.array(dtype=Any),
):
    """Acceleration and de/dt of particle i; writes row F[i] and the viscous signal max_j |phi_ij|.

    grad_h = 0, the report's scheme (constant h): with P = p/rho^2 and h_ij = (h_i + h_j)/2,
        dv_i/dt = -sum_j m_j (P_i + P_j + Pi_ij) grad_i W_ij(h_ij)                        (9)
        de_i/dt = 1/2 sum_j m_j (P_i + P_j + Pi_ij) v_ij . grad_i W_ij(h_ij)              (14)
    grad_h = 1, adaptive h (Springel & Hernquist 2002; Price 2012 eqs. 35, 39):
        dv_i/dt = -sum_j m_j [P_i/Omega_i gW(h_i) + P_j/Omega_j gW(h_j) + Pi_ij gWbar]
        de_i/dt = P_i/Omega_i sum_j m_j v_ij . gW(h_i) + 1/2 sum_j m_j Pi_ij v_ij . gWbar
      with gWbar = (gW(h_i) + gW(h_j))/2.
    Pi_ij, form 0: Monaghan's viscosity, eqs. (10)-(12): phi_ij = h_ij v_ij.x_ij / (r^2 + (eps h_ij)^2),
        Pi_ij = (-alpha_ij cbar phi + beta_ij phi^2) / rhobar;
    form 1: the signal-velocity form (Monaghan 1997; GADGET-2, Springel 2005 eq. 14):
        w_ij = v_ij.x_ij / r, v_sig = c_i + c_j - beta_ij w_ij, Pi_ij = -1/2 alpha_ij v_sig w_ij / rhobar.
    Both act on approaching pairs only. The sound speed inside Pi is visc_c_factor * c (the report's
    sqrt((gamma-1)e) is c/sqrt(gamma), eq. 13). With use_alpha_particle, alpha_ij is the mean of the
    particles' switch values and beta_ij = beta alpha_ij / alpha (alpha is then alpha_max); with
    use_balsara both are multiplied by (f_i + f_j)/2 (Balsara 1995).
    alpha_u > 0 adds artificial conductivity (Price 2008):
        de_i/dt += sum_j m_j alpha_u v_sig^u (e_i - e_j) F_ij / rhobar,   F_ij = r_hat . gW (<= 0),
    v_sig^u = sqrt(|p_i - p_j| / rhobar) (cond_signal 0) or |v_ij . r_hat| (cond_signal 1); the pair
    term is antisymmetric, so total energy is conserved exactly.
    ``kind``: kernel id (0 = cubic spline, eq. 1); ``period``: periodic length per axis (0: open).
    want_div = 1 (viscosity switches) also writes, from the same pair loop,
        div v_i = -1/(Omega_i rho_i) sum_j m_j v_ij . gW   (gW(h_i), or gW(h_ij) for constant h)
        v_signal_i = max_j (c_i + c_j)/2 - min(0, v_ij . r_hat)   (adiabatic c; Cullen & Dehnen 2010)
    """
    i = split_index(wp.tid(), part, parts)
    if i >= count:
        return
    i = order[i]  # cell order: neighbouring threads share neighbours in cache
    xi = points[i]
    zero = type(alpha)(0.0)
    half = type(alpha)(0.5)
    two = support_factor(kind, alpha)  # the support radius in units of h (2 for the cubic spline)
    vi = type(xi)(Y[i, 3], Y[i, 4], Y[i, 5])
    hi = h[i]
    rhoi = density[i]
    Pi_i = p_over_rho2[i]
    Pi_i_omega = Pi_i / omega[i]
    # grad W(h_i) = dx * grad_factor_i * f'(R)/R with R = r/h_i (eq. 2), reused for h_j == h_i
    grad_factor_i = kernel_norm(kind, dim, hi) / (hi * hi)
    inv_hi = type(hi)(1.0) / hi
    norm_unit = kernel_norm(kind, dim, type(hi)(1.0))  # sigma_d (W = sigma_d f(R) / h^d)
    ci = sound_speed[i] * visc_c_factor
    alpha_i = alpha
    if use_alpha_particle != 0:
        alpha_i = alpha_particle[i]
    balsara_i = type(alpha)(1.0)
    if use_balsara != 0:
        balsara_i = balsara[i]
    ei = Y[i, 6]
    p_i = pressure[i]
    acc = type(xi)(zero, zero, zero)
    dedt = zero
    max_phi = zero
    div_sum = zero
    vsig_i = sound_speed[i]
    # pairs interact where r < 2 max(h_i, h_j). n_levels = 0: one query out to 2 h_max (a device
    # scalar), or to 2 reach_i >= 2 max_j h_j over the particles that can interact (1-D, see
    # neighbour_reach). n_levels > 0 (2-D/3-D adaptive h, neighbours.LevelGrids): the particles
    # of levels up to i's own (h_j <= cap_li) come from one query of the cell-ordered grid out to
    # 2 min(reach_i, cap_li); those of each higher level whose range (cap_(l-1), cap_l] reaches
    # below reach_i from a grouped query of that level out to 2 min(reach_i, cap_l). The levels
    # partition the particles, so every interacting pair is taken once.
    reach_i = hi
    radius = two * wp.max(hi, h_max[h_max_slot])
    if use_reach != 0:
        reach_i = reach[i]
        radius = two * reach_i
    level_i = int(0)
    if n_levels > 0:
        level_i = level_of[i]
        radius = two * wp.min(reach_i, level_cap[level_i])
    query = wp.hash_grid_query(grid, xi, radius)
    level = int(-1)
    s_i2 = two * two * hi * hi
    while level < n_levels:
        k = int(0)
        while wp.hash_grid_query_next(query, k):
            # the gather's candidate k is one of the cell-ordered copies (contiguous per cell),
            # j = order[k] indexes the rest; a level grid holds the particles themselves
            j = k
            xj = xi
            hj = hi
            if level < 0:
                xj = sorted_points[k]
                hj = sorted_h[k]
                j = order[k]
            else:
                xj = points[k]
                hj = h[k]
            dx = min_image(xi - xj, period)
            r2 = wp.dot(dx, dx)  # tested squared: no square root for the candidates outside
            s_j2 = two * two * hj * hj
            near = j != i and r2 < wp.max(s_i2, s_j2)
            if n_levels > 0 and level < 0:
                near = near and level_of[j] <= level_i
            if near:
                r = wp.sqrt(r2)
                vj = type(xi)(Y[j, 3], Y[j, 4], Y[j, 5])
                vij = vi - vj
                hij = half * (hi + hj)
                rhoj = density[j]
                Pj = p_over_rho2[j]
                # artificial viscosity, eqs. (10)-(12) or the signal-velocity form
                visc = zero
                vdotx = wp.dot(vij, dx)
                if vdotx < zero:
                    alpha_ij = alpha
                    beta_ij = beta
                    if use_alpha_particle != 0:
                        alpha_ij = half * (alpha_i + alpha_particle[j])
                        beta_ij = beta * alpha_ij / alpha
                    if use_balsara != 0:
                        f_ij = half * (balsara_i + balsara[j])
                        alpha_ij = alpha_ij * f_ij
                        beta_ij = beta_ij * f_ij
                    if form == 0:
                        eps_h = visc_eps * hij
                        phi = hij * vdotx / (r * r + eps_h * eps_h)
                        cbar = half * (ci + sound_speed[j] * visc_c_factor)
                        rhobar = half * (rhoi + rhoj)
                        visc = (-alpha_ij * cbar * phi + beta_ij * phi * phi) / rhobar
                        max_phi = wp.max(max_phi, -phi)
                    else:
                        w = vdotx / r
                        v_sig = ci + sound_speed[j] * visc_c_factor - beta_ij * w
                        rhobar = half * (rhoi + rhoj)
                        visc = -half * alpha_ij * v_sig * w / rhobar
                        max_phi = wp.max(max_phi, -w)
                mj = mass[j]
                gw = dx
                if grad_h == 0:
                    if hj == hi:
                        gw = dx * (grad_factor_i * kernel_shape_df_over_R(kind, dim, r * inv_hi))
                    else:
                        gw = kernel_grad_w_k(kind, dx, r, hij, dim)
                    coef = Pi_i + Pj + visc
                    acc -= (mj * coef) * gw
                    dedt += half * mj * coef * wp.dot(vij, gw)
                    if want_div != 0:
                        div_sum += mj * wp.dot(vij, gw)
                else:
                    # grad W(h_i), grad W(h_j) (eq. 2) with the constants of h_i per thread and
                    # one division for h_j
                    gwi = dx * (grad_factor_i * kernel_shape_df_over_R(kind, dim, r * inv_hi))
                    inv_hj = type(hi)(1.0) / hj
                    gf_j = norm_unit * inv_hj * inv_hj * inv_hj
                    if dim >= 2:
                        gf_j = gf_j * inv_hj
                    if dim == 3:
                        gf_j = gf_j * inv_hj
                    gwj = dx * (gf_j * kernel_shape_df_over_R(kind, dim, r * inv_hj))
                    gw = half * (gwi + gwj)
                    acc -= mj * (Pi_i_omega * gwi + (Pj / omega[j]) * gwj + visc * gw)
                    dedt += mj * (Pi_i_omega * wp.dot(vij, gwi) + half * visc * wp.dot(vij, gw))
                    if want_div != 0:
                        div_sum += mj * wp.dot(vij, gwi)
                if want_div != 0 and r > zero:
                    vsig_i = wp.max(vsig_i, half * (sound_speed[i] + sound_speed[j]) - wp.min(zero, vdotx / r))
                if alpha_u > zero and r > zero:
                    # artificial conductivity (Price 2008) on the symmetric pair gradient gw
                    rhobar_u = half * (rhoi + rhoj)
                    v_u = zero
                    if cond_signal == 0:
                        v_u = wp.sqrt(wp.abs(p_i - pressure[j]) / rhobar_u)
                    else:
                        v_u = wp.abs(vdotx) / r
                    F_ij = wp.dot(gw, dx) / r
                    dedt += mj * alpha_u * v_u * (ei - Y[j, 6]) * F_ij / rhobar_u
        # the next level above i's whose h range (cap_(l-1), cap_l] reaches below reach_i, if any
        if level < 0:
            level = level_i
        level += 1
        while level < n_levels and not (level_cap[level - 1] < reach_i):
            level += 1
        if level < n_levels:
            query = wp.hash_grid_query(level_grids[level], xi, two * wp.min(reach_i, level_cap[level]), level)
    F[i, 0] = vi[0]
    F[i, 1] = vi[1]
    F[i, 2] = vi[2]
    F[i, 3] = acc[0]
    F[i, 4] = acc[1]
    F[i, 5] = acc[2]
    F[i, 6] = dedt
    signal[i] = max_phi
    if want_div != 0:
        div_v[i] = -div_sum / (omega[i] * rhoi)
        v_signal[i] = vsig_i


@wp.kernel
def velocity_gradients(
    part: int,
    parts: int,
    count: int,
    grid: wp.uint64,
    points: wp.array(dtype=Any),
    Y: wp.array2d(dtype=Any),
    mass: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    density: wp.array(dtype=Any),
    omega: wp.array(dtype=Any),
    sound_speed: wp.array(dtype=Any),
    div_old: wp.array(dtype=Any),
    kind: int,
    period: Any,
    dim: int,
    balsara: wp.array(dtype=Any),
    limiter: wp.array(dtype=Any),
):
    """The Balsara factor and the Cullen & Dehnen limiter of particle i (2-D and 3-D scenes; in
    1-D there is no curl and no shear, and both are 1). One pass over r < support h_i:

    V_ab = -1/(Omega_i rho_i) sum_j m_j (v_i - v_j)_a d_b W_ij(h_i) (Price 2012 eq. 45 with the
    grad-h factor), div v = tr V, curl v from its antisymmetric part, S = its symmetric traceless
    part (over the first ``dim`` axes).
      balsara_i = |div v| / (|div v| + |curl v| + 1e-4 c_i/h_i)   (Balsara 1995)
      limiter_i = |2(1-R_i)^4 div v|^2 / (|2(1-R_i)^4 div v|^2 + tr(S S^T))    (Cullen & Dehnen
                  2010 eq. 18), R_i = 1/rho_i sum_j sign(div v_j) m_j W_ij with the div v of the
                  previous step (div_old); 1 where both terms vanish
    """
    i = split_index(wp.tid(), part, parts)
    if i >= count:
        return
    i = wp.hash_grid_point_id(grid, i)  # cell order: neighbouring threads share neighbours in cache
    xi = points[i]
    hi = h[i]
    zero = type(hi)(0.0)
    half = type(hi)(0.5)
    one = type(hi)(1.0)
    support = support_factor(kind, hi) * hi
    vi = type(xi)(Y[i, 3], Y[i, 4], Y[i, 5])
    ci = sound_speed[i]
    V = wp.outer(vi - vi, vi - vi)
    R = zero
    query = wp.hash_grid_query(grid, xi, support)
    j = int(0)
    while wp.hash_grid_query_next(query, j):
        dx = min_image(xi - points[j], period)
        r = wp.length(dx)
        if r < support:
            mj = mass[j]
            sgn = one
            if div_old[j] < zero:
                sgn = -one
            R += sgn * mj * kernel_w_k(kind, r, hi, dim)
            if j != i:
                vij = vi - type(xi)(Y[j, 3], Y[j, 4], Y[j, 5])
                V -= mj * wp.outer(vij, kernel_grad_w_k(kind, dx, r, hi, dim))
    rhoi = density[i]
    V = V * (one / (omega[i] * rhoi))
    R = R / rhoi
    div = zero
    for a in range(dim):
        div += V[a, a]
    curl = type(xi)(V[2, 1] - V[1, 2], V[0, 2] - V[2, 0], V[1, 0] - V[0, 1])
    shear = zero
    d = type(hi)(float(dim))
    for a in range(dim):
        for b in range(dim):
            s_ab = half * (V[a, b] + V[b, a])
            if a == b:
                s_ab = s_ab - div / d
            shear += s_ab * s_ab
    f = one
    if dim > 1:
        f = wp.abs(div) / (wp.abs(div) + wp.length(curl) + type(hi)(0.0001) * ci / hi)
    q = one - R
    q2 = q * q
    lim_div = type(hi)(2.0) * q2 * q2 * div
    lim = one
    if lim_div * lim_div + shear > zero:
        lim = lim_div * lim_div / (lim_div * lim_div + shear)
    balsara[i] = f
    limiter[i] = lim


@wp.kernel
def viscosity_switch_update(
    mode: int,
    dt: wp.array(dtype=Any),
    div_v: wp.array(dtype=Any),
    limiter: wp.array(dtype=Any),
    v_signal: wp.array(dtype=Any),
    sound_speed: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    alpha_min: Any,
    alpha_max: Any,
    decay: Any,
    support: Any,
    alpha: wp.array(dtype=Any),
    div_old: wp.array(dtype=Any),
):
    """Advance particle i's viscosity coefficient over the step dt[0] just taken (once per step).

    mode 1, Morris & Monaghan (1997) with the bounded source of Rosswog et al. (2000):
        d alpha/dt = -(alpha - alpha_min)/tau + S (alpha_max - alpha),  S = max(-div v, 0),
        tau = h / (decay c); integrated exactly over dt with S and tau frozen (stays inside
        [alpha_min, alpha_max] for any dt).
    mode 2, Cullen & Dehnen (2010, eqs. 13-16): A = limiter max(-d(div v)/dt, 0) with d(div v)/dt
        the change of div v over the step, alpha_loc = alpha_max H^2 A / (v_sig^2 + H^2 A) (at
        least alpha_min) with H = support h, CD10's smoothing length (the support radius);
        alpha = alpha_loc if alpha < alpha_loc, else it decays towards alpha_loc as exp(-dt/tau),
        tau = H / (decay v_sig) (CD10: H / (2 l v_sig), l = 0.05, so decay = 0.1).
    div_old takes the current div v for the next step.
    """
    i = wp.tid()
    step = dt[0]
    a = alpha[i]
    zero = type(a)(0.0)
    div = div_v[i]
    hi = h[i]
    if step > zero:
        if mode == 1:
            inv_tau = decay * sound_speed[i] / hi
            S = wp.max(-div, zero)
            b = inv_tau + S
            if b > zero:
                a_eq = (alpha_min * inv_tau + S * alpha_max) / b
                a = a_eq + (a - a_eq) * wp.exp(-b * step)
        else:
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
def bin_max_h(points: wp.array(dtype=Any), h: wp.array(dtype=Any), inv_cell: Any, n_bins: int, bin_h: wp.array(dtype=Any)):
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
    h_max: wp.array(dtype=Any),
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
    radius = support * h_max[h_max_slot]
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
    support reach_i. The marks are set by the density passes (density_sums with mark = 1), each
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
def fill_values(dst: wp.array(dtype=Any), value: Any):
    i = wp.tid()
    dst[i] = value


@wp.kernel
def copy_values(src: wp.array(dtype=Any), dst: wp.array(dtype=Any)):
    """dst = src (a launch, so that it is part of a captured step)."""
    i = wp.tid()
    dst[i] = src[i]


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
