"""Row updates of individual time steps (integrators.IndividualLeapfrog); one thread per particle.

A block of length T (device dt[0]) is divided into 2^B ticks (B = time bins, tick = T / 2^B).
Particle i sits in bin k_i: its step is dt_i = T / 2^k_i = 2^(B - k_i) ticks, from tick_begin_i
to tick_end_i. Kick-drift-kick per bin (Springel 2005, sec. 4; SWIFT's time bins):

    at tick_begin_i:  v_i += dt_i/2 a_i,  e_i += dt_i/2 (de/dt)_i          (opening half kick)
    every substep:    x_i += (t_next - t_now) v_i  for all particles       (drift)
    at tick_end_i:    a_i, (de/dt)_i evaluated at the predicted state;
                      v_i += dt_i/2 a_i, e_i += dt_i/2 (de/dt)_i           (closing half kick)
                      next bin: own limit, then the limiter (kernels/pairs/limiter.py)

so between its kicks a particle moves with its half-step velocity, as in the global leapfrog.
With pairwise kicks (pairs/pair_kicks.py) these kicks stay, and the pair-kick pass adds what
each pair owes beyond them; kick_close and kick_open hold each active particle's c_i = dt_old/2
and o_i = dt_new/2 for it.
The force evaluation reads every particle at the current tick t: positions are drifted, and
velocity and energy are predicted from the half-step values,
    v_i(t) = v_i,1/2 + (t - t_mid,i) a_i,   t_mid,i = (tick_begin_i + tick_end_i) / 2,
which for an active particle (t = tick_end_i) is v_i,1/2 + dt_i/2 a_i, the global leapfrog's
predicted velocity. Columns of Y and F: 0-2 position, 3-5 velocity, 6 internal energy.

With gravity once per block (``block_gravity``; timesteps.py) F holds the hydrodynamic
derivative plus g_i of the block's start (G, columns 3-5), frozen through the block, so every
kick above kicks gravity too, on the particle's own steps; at the block's end g is evaluated for
all and the closing kick adds (T/2 - dt_i/2)(g_new - g_old), which makes each particle's
gravity impulse over the block T/2 (g_old + g_new) whatever its bins. With ``split`` gravity
(timesteps.py) the same impulse is given as T/2 g_old in the block's opening kick and T/2 g_new
in its closing one, and the kicks in between are hydrodynamic alone (F - g_old).
"""

from typing import Any

import warp as wp

from . import instantiate


@wp.func
def bin_step(T: Any, limit: Any, t: int, bins: int):
    """The largest step T / 2^k (k = 0 .. bins) not above ``limit`` that may start at tick t (t a
    multiple of its 2^(bins - k) ticks). Returns (k, step); k = bins + 1 if none fits."""
    k = int(0)
    step = T
    while k <= bins:
        if step <= limit and t % (1 << (bins - k)) == 0:
            return k, step
        step = step * type(T)(0.5)
        k += 1
    return k, step


@wp.kernel
def open_block(
    Y: wp.array2d(dtype=Any),
    F: wp.array2d(dtype=Any),
    dt_limit: wp.array(dtype=Any),
    dt: wp.array(dtype=Any),
    bins: int,
    tick_begin: wp.array(dtype=wp.int32),
    tick_end: wp.array(dtype=wp.int32),
    tick_end_value: wp.array(dtype=Any),
    time_bin: wp.array(dtype=wp.int32),
    unfit: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    density: wp.array(dtype=Any),
    h_eval: wp.array(dtype=Any),
    density_eval: wp.array(dtype=Any),
    kick_close: wp.array(dtype=Any),
    kick_open: wp.array(dtype=Any),
    pending: wp.array2d(dtype=Any),
    split: int,
    G: wp.array2d(dtype=Any),
):
    """Start of a block (all particles synchronised at tick 0, just evaluated): each particle's
    bin from its limit, its h and density as the base of their prediction, its opening half kick
    (its weight in kick_open, none closing, nothing owed yet by the pair kicks, pairs/pair_kicks.py).
    With ``split`` gravity (F = hydro + g_old) the block's whole opening gravity kick T/2 g_old
    is given here: v_i += dt_i/2 F_i + (T/2 - dt_i/2) g_old."""
    i = wp.tid()
    h_eval[i] = h[i]
    density_eval[i] = density[i]
    T = dt[0]
    k, step = bin_step(T, dt_limit[i], 0, bins)
    unfit[i] = type(T)(0.0)
    if k > bins:
        unfit[i] = type(T)(1.0)
        k = bins
        step = T / type(T)(float(1 << bins))
    ticks = 1 << (bins - k)
    time_bin[i] = k
    tick_begin[i] = 0
    tick_end[i] = ticks
    tick_end_value[i] = type(T)(float(ticks))
    half = type(T)(0.5) * step
    kick_close[i] = type(T)(0.0)
    kick_open[i] = half
    for c in range(3, 7):
        Y[i, c] = Y[i, c] + half * F[i, c]
        pending[i, c] = type(T)(0.0)
    if split != 0:
        rest = type(T)(0.5) * T - half
        for c in range(3, 6):
            Y[i, c] = Y[i, c] + rest * G[i, c]


@wp.kernel
def drift_all(Y: wp.array2d(dtype=Any), ticks: wp.array(dtype=wp.int32), tick_dt: wp.array(dtype=Any)):
    """x_i += (t_next - t_now) v_i for every particle (ticks = [t_now, t_next])."""
    i = wp.tid()
    span = type(tick_dt[0])(float(ticks[1] - ticks[0])) * tick_dt[0]
    for c in range(3):
        Y[i, c] = Y[i, c] + span * Y[i, c + 3]


@wp.kernel
def predict(
    Y: wp.array2d(dtype=Any),
    F: wp.array2d(dtype=Any),
    ticks: wp.array(dtype=wp.int32),
    tick_dt: wp.array(dtype=Any),
    tick_begin: wp.array(dtype=wp.int32),
    tick_end: wp.array(dtype=wp.int32),
    predict_h: int,
    dimension: int,
    div_v: wp.array(dtype=Any),
    h_eval: wp.array(dtype=Any),
    density_eval: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    density: wp.array(dtype=Any),
    Y_pred: wp.array2d(dtype=Any),
    active: wp.array(dtype=Any),
    wake: wp.array(dtype=wp.int32),
    halo: wp.array(dtype=Any),
    split: int,
    G: wp.array2d(dtype=Any),
    end_tick: int,
):
    """The state every particle has at t_next = ticks[1] (module docstring), active_i = 1 for
    the particles whose step ends there, and no wake-up request yet (wake_i = -1).

    With adaptive h (``predict_h``), an inactive particle's h and density follow its last
    evaluation's div v (dh/dt = h div v / d, drho/dt = -rho div v; Springel 2005, sec. 4):
        h_i = h_i,eval exp(div v_i (t - t_eval) / d),  rho_i = rho_i,eval exp(-div v_i (t - t_eval))
    with t_eval = tick_begin_i, so its neighbours see its support and density where it is now;
    an active particle starts its Newton solve for h from its last prediction.

    No particle is marked yet as an active one's neighbour (halo_i = 0, pairs/pair_kicks.py).

    With ``split`` gravity the velocity holds the block's whole opening gravity kick T/2 g_old
    from the block's start (``end_tick`` = T in ticks), where held gravity would have given g_old t
    by time t; the particles are predicted with the velocity they would have with held gravity,
        v_i(t) = v_i,1/2 + lag F_i - (T/2 - t) g_old,i - lag g_old,i
    (F_i = hydro + g_old), so that the pressure, viscosity and energy terms do not see the early
    kick as a velocity jump between particles in different bins (measured on a relaxed planet:
    over 10 dynamical times an energy error 3.5x smaller than predicting with the hydrodynamic
    derivative alone, 3.0e-4 against 1.0e-3 of |E_grav|). At the
    block's end (t = T) this is v + lag F + (T/2 - lag) g_old, the closing kick with g_old
    standing in for g_new, not yet evaluated; for a particle in bin 0 exactly the global step's
    prediction."""
    i = wp.tid()
    wake[i] = -1
    halo[i] = type(tick_dt[0])(0.0)
    t = ticks[1]
    zero = type(tick_dt[0])(0.0)
    active[i] = zero
    if tick_end[i] == t:
        active[i] = type(zero)(1.0)
    elif predict_h != 0:
        growth = div_v[i] * (type(zero)(float(t - tick_begin[i])) * tick_dt[0])
        h[i] = h_eval[i] * wp.exp(growth / type(zero)(float(dimension)))
        density[i] = density_eval[i] * wp.exp(-growth)
    # t - t_mid in time: (2 t - tick_begin - tick_end) ticks / 2
    lag = type(zero)(float(2 * t - tick_begin[i] - tick_end[i])) * (type(zero)(0.5) * tick_dt[0])
    for c in range(3):
        Y_pred[i, c] = Y[i, c]
    for c in range(3, 7):
        Y_pred[i, c] = Y[i, c] + lag * F[i, c]
    if split != 0:
        # v + lag F + (t - T/2 - lag) g_old (docstring)
        rest = type(zero)(float(t)) * tick_dt[0] - type(zero)(0.5) * (type(zero)(float(end_tick)) * tick_dt[0]) - lag
        for c in range(3, 6):
            Y_pred[i, c] = Y_pred[i, c] + rest * G[i, c]


@wp.kernel
def close(
    Y: wp.array2d(dtype=Any),
    F: wp.array2d(dtype=Any),
    dt_limit: wp.array(dtype=Any),
    dt: wp.array(dtype=Any),
    ticks: wp.array(dtype=wp.int32),
    tick_dt: wp.array(dtype=Any),
    bins: int,
    active: wp.array(dtype=Any),
    tick_begin: wp.array(dtype=wp.int32),
    tick_end: wp.array(dtype=wp.int32),
    time_bin: wp.array(dtype=wp.int32),
    unfit: wp.array(dtype=Any),
    h: wp.array(dtype=Any),
    density: wp.array(dtype=Any),
    h_eval: wp.array(dtype=Any),
    density_eval: wp.array(dtype=Any),
    step_done: wp.array(dtype=Any),
    block_gravity: int,
    G_old: wp.array2d(dtype=Any),
    G_new: wp.array2d(dtype=Any),
    kick_close: wp.array(dtype=Any),
    kick_open: wp.array(dtype=Any),
    split: int,
):
    """For each active particle: its new h and density as the base of their prediction, the
    closing half kick with its new derivative, then (unless the
    block ends here) its tentative next bin, the largest step its new limit allows that is
    synchronised at this tick (a step grows only where the coarser bin starts).
    step_done[i]: the step that ended here (0 for the inactive particles).
    With ``block_gravity``, at the block's end (every particle active, F = hydro + g_new) the
    closing kick is the one with g_old plus T/2 (g_new - g_old):
        v_i += dt_i/2 (F_i - g_new + g_old) + T/2 (g_new - g_old)
             = dt_i/2 F_i + (T/2 - dt_i/2)(g_new - g_old).
    With ``split`` gravity a closing kick within the block is hydrodynamic alone,
    v_i += dt_i/2 (F_i - g_old), and the one at the block's end gives the block's closing gravity
    kick T/2 g_new whole: v_i += dt_i/2 F_i + (T/2 - dt_i/2) g_new (F_i = hydro + g_new)."""
    i = wp.tid()
    T = dt[0]
    if active[i] == type(T)(0.0):
        step_done[i] = type(T)(0.0)
        return
    h_eval[i] = h[i]
    density_eval[i] = density[i]
    t = ticks[1]
    step = type(T)(float(tick_end[i] - tick_begin[i])) * tick_dt[0]
    step_done[i] = step
    half = type(T)(0.5) * step
    kick_close[i] = half  # the pair kicks' weights (pairs/pair_kicks.py): reopen sets kick_open
    kick_open[i] = type(T)(0.0)
    for c in range(3, 7):
        Y[i, c] = Y[i, c] + half * F[i, c]
    tick_begin[i] = t
    if t == (1 << bins):
        if block_gravity != 0:
            rest = type(T)(0.5) * T - half
            for c in range(3, 6):
                if split != 0:
                    Y[i, c] = Y[i, c] + rest * G_new[i, c]
                else:
                    Y[i, c] = Y[i, c] + rest * (G_new[i, c] - G_old[i, c])
        return
    if split != 0:
        for c in range(3, 6):
            Y[i, c] = Y[i, c] - half * G_old[i, c]
    k, step = bin_step(T, dt_limit[i], t, bins)
    if k > bins:
        unfit[i] = type(T)(1.0)
        k = bins
    time_bin[i] = k


@wp.kernel
def reopen(
    Y: wp.array2d(dtype=Any),
    F: wp.array2d(dtype=Any),
    ticks: wp.array(dtype=wp.int32),
    tick_dt: wp.array(dtype=Any),
    bins: int,
    active: wp.array(dtype=Any),
    bin_floor: wp.array(dtype=wp.int32),
    wake: wp.array(dtype=wp.int32),
    tick_begin: wp.array(dtype=wp.int32),
    tick_end: wp.array(dtype=wp.int32),
    tick_end_value: wp.array(dtype=Any),
    time_bin: wp.array(dtype=wp.int32),
    kick_open: wp.array(dtype=Any),
    pair_kicks: int,
    block_gravity: int,
    G: wp.array2d(dtype=Any),
    split: int,
):
    """After the limiter pass (kernels/pairs/limiter.py), unless the block ends here:

    active i: final bin max(tentative, floor_i) (finer bins are synchronised wherever coarser
        ones are), its step's end tick and its opening half kick;
    inactive j woken into bin w > k_j: its step is cut to end at the next tick of bin w, and the
        half kick and the drift it had are corrected to the shorter step (Durier & Dalla Vecchia
        2012): with a = its derivative at tick_begin, dt_old and dt_new its step before and after,
            dv = (dt_new - dt_old)/2 a,   v += dv,   x += dv (t - tick_begin),
        which is the state it would have had with dt_new from the start.
        With pair kicks (``pair_kicks``) the hydrodynamic part of that opening kick was shared
        with its neighbours, pair by pair (pairs/pair_kicks.py), and is left as it was, so that
        the pairs' impulses stay equal and opposite; only the block's gravity G it holds
        (``block_gravity``) is corrected, so that its gravity impulse over the block stays
        T/2 (g_old + g_new).
        With ``split`` gravity the kicks within the block are hydrodynamic alone (F - g_old), and
        a woken particle's gravity, given at the block's ends, needs no correction."""
    i = wp.tid()
    t = ticks[1]
    if t == (1 << bins):
        return
    dt0 = tick_dt[0]
    zero = type(dt0)(0.0)
    if active[i] != zero:
        k = wp.max(time_bin[i], bin_floor[i])
        span = 1 << (bins - k)
        time_bin[i] = k
        tick_end[i] = t + span
        tick_end_value[i] = type(dt0)(float(t + span))
        half = type(dt0)(0.5) * (type(dt0)(float(span)) * dt0)
        kick_open[i] = half
        for c in range(3, 7):
            Y[i, c] = Y[i, c] + half * F[i, c]
        if split != 0:
            for c in range(3, 6):
                Y[i, c] = Y[i, c] - half * G[i, c]
        return
    w = wake[i]
    if w <= time_bin[i]:
        return
    span = 1 << (bins - w)
    new_end = (t // span + 1) * span
    if new_end >= tick_end[i]:
        return
    change = type(dt0)(0.5) * (type(dt0)(float(new_end - tick_end[i])) * dt0)
    elapsed = type(dt0)(float(t - tick_begin[i])) * dt0
    for c in range(3):
        a = F[i, c + 3]
        if pair_kicks != 0:  # split gravity comes only with pairwise kicks (scene.py)
            a = zero
            if block_gravity != 0 and split == 0:
                a = G[i, c + 3]
        dv = change * a
        Y[i, c + 3] = Y[i, c + 3] + dv
        Y[i, c] = Y[i, c] + dv * elapsed
    if pair_kicks == 0:
        Y[i, 6] = Y[i, 6] + change * F[i, 6]
    time_bin[i] = w
    tick_end[i] = new_end
    tick_end_value[i] = type(dt0)(float(new_end))


@wp.kernel
def clear_gravity(G: wp.array2d(dtype=Any)):
    """g_i = 0 (columns 3-5 of G) before the gravity term adds into it."""
    i = wp.tid()
    for c in range(3, 6):
        G[i, c] = type(G[i, 0])(0.0)


@wp.kernel
def add_gravity(F: wp.array2d(dtype=Any), G: wp.array2d(dtype=Any), active: wp.array(dtype=Any)):
    """F_i += g_i (columns 3-5) for the active particles: their new hydrodynamic derivative plus
    the block's gravity."""
    i = wp.tid()
    if active[i] != type(active[i])(0.0):
        for c in range(3, 6):
            F[i, c] = F[i, c] + G[i, c]


@wp.kernel
def copy_gravity(src: wp.array2d(dtype=Any), dst: wp.array2d(dtype=Any)):
    """dst = src (columns 3-5): g of the block's end becomes the next block's g."""
    i = wp.tid()
    for c in range(3, 6):
        dst[i, c] = src[i, c]


@wp.kernel
def gravity_time_step(h: wp.array(dtype=Any), G: wp.array2d(dtype=Any), c_gravity: Any, dt_out: wp.array(dtype=Any)):
    """The longest block over which particle i's gravity may stay frozen: C_grav sqrt(h_i / |g_i|)
    (``c_gravity`` = integrator.gravity_factor; the form of the force limit of
    reduce.courant_time_step with the gravitational acceleration alone, GADGET-2's criterion
    with the softening length h_i)."""
    i = wp.tid()
    hi = h[i]
    dt = type(hi)(1.0e30)
    g2 = G[i, 3] * G[i, 3] + G[i, 4] * G[i, 4] + G[i, 5] * G[i, 5]
    if g2 > type(hi)(0.0):
        dt = c_gravity * wp.sqrt(hi / wp.sqrt(g2))
    dt_out[i] = dt


instantiate(globals())
