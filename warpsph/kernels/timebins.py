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

The kernels are generated per :class:`BinOptions` (``timebin_kernels``): whether gravity is held
per block, split into the block's end kicks, whether the hydrodynamic kicks are pairwise, whether
h is predicted, and the dimension are constants of the generated code (``wp.static``), so a scene
compiles only the kicks it gives. They read the block's arrays from one :func:`block_fields`
struct. All kernels of one option set and precision are one Warp module, named by both: a
module's compilation has a fixed cost of seconds on a CPU, so a scene pays for one.
"""

import functools
from dataclasses import dataclass

import warp as wp

from .pairs.structs import NO_ADJOINT


@dataclass(frozen=True)
class BinOptions:
    """What the row kernels of individual time steps are generated for (timesteps.py)."""

    block_gravity: bool  # gravity once per block, held through it (G); gravity_steps block or split
    split_gravity: bool  # the block's gravity as two half kicks at its ends (gravity_steps: split)
    pair_kicks: bool  # pairwise hydrodynamic kicks (pairs/pair_kicks.py)
    predict_h: bool  # adaptive h: inactive particles' h and density follow their div v
    dimension: int

    @property
    def tag(self) -> str:
        """A short name of the option set, part of the generated module's name."""
        flags = (self.block_gravity, self.split_gravity, self.pair_kicks, self.predict_h)
        flags = "".join("1" if f else "0" for f in flags)
        return f"{flags}_{self.dimension}d"


@functools.cache
def block_fields(scalar):
    """Struct of everything the time-bin kernels read and write, in precision ``scalar``: the
    state rows and derivatives, the per-particle bins and ticks, the kick weights, the block's
    gravity. Built once per integrator (the arrays keep their addresses for the step graphs)."""

    @wp.struct
    class BlockFields:
        Y: wp.array2d(dtype=scalar)  # state rows (x, v, e), half-step velocities and energies
        F: wp.array2d(dtype=scalar)  # derivatives of the last evaluation
        Y_pred: wp.array2d(dtype=scalar)  # the state predicted to the current tick
        dt_limit: wp.array(dtype=scalar)  # each particle's own step limit
        dt: wp.array(dtype=scalar)  # dt[0]: the block length T
        bins: int  # B: the block is 2^B ticks
        ticks: wp.array(dtype=wp.int32)  # [t_now, t_next] of the substep
        tick_dt: wp.array(dtype=scalar)  # tick_dt[0] = T / 2^B
        tick_begin: wp.array(dtype=wp.int32)
        tick_end: wp.array(dtype=wp.int32)
        tick_end_value: wp.array(dtype=scalar)  # tick_end as a scalar, for the reducer's min
        time_bin: wp.array(dtype=wp.int32)
        unfit: wp.array(dtype=scalar)  # 1 where a limit is below the finest bin's step
        active: wp.array(dtype=scalar)  # 1 where a particle's step ends at t_next
        bin_floor: wp.array(dtype=wp.int32)  # limiter: the finest bin of i's neighbours - 2
        wake: wp.array(dtype=wp.int32)  # limiter: the bin an inactive particle is woken into
        halo: wp.array(dtype=scalar)  # pair kicks: 1 for an inactive neighbour of an active particle
        h: wp.array(dtype=scalar)  # smoothing lengths (predicted for the inactive particles)
        density: wp.array(dtype=scalar)
        h_eval: wp.array(dtype=scalar)  # h and density of each particle's last evaluation
        density_eval: wp.array(dtype=scalar)
        div_v: wp.array(dtype=scalar)  # div v of each particle's last evaluation
        step_done: wp.array(dtype=scalar)  # the step that ended at this tick (0 if none)
        kick_close: wp.array(dtype=scalar)  # pair kicks' weights c_i = dt_old/2, o_i = dt_new/2
        kick_open: wp.array(dtype=scalar)
        pending: wp.array2d(dtype=scalar)  # what the pair kicks owe a particle
        G: wp.array2d(dtype=scalar)  # block gravity: g of the block's start (columns 3-5)
        G_new: wp.array2d(dtype=scalar)  # block gravity: g of the block's end

    return BlockFields


@functools.cache
def timebin_kernels(options: BinOptions, scalar):
    """The row kernels of individual time steps for ``options`` in precision ``scalar``, as a
    namespace with open_block, predict, close, reopen (each taking one :func:`block_fields`
    struct), drift_all and the block-gravity helpers clear_gravity, add_gravity, copy_gravity,
    gravity_time_step (a few arrays each)."""
    BLOCK_GRAVITY, SPLIT, PAIR_KICKS = options.block_gravity, options.split_gravity, options.pair_kicks
    PREDICT_H, DIM = options.predict_h, options.dimension
    Fields = block_fields(scalar)
    module = f"warpsph.kernels.timebins.{scalar.__name__}_{options.tag}"
    wp.set_module_options(NO_ADJOINT, module=module)

    @wp.func
    def bin_step(T: scalar, limit: scalar, t: int, bins: int):
        """The largest step T / 2^k (k = 0 .. bins) not above ``limit`` that may start at tick t (t a
        multiple of its 2^(bins - k) ticks). Returns (k, step); k = bins + 1 if none fits."""
        k = int(0)
        step = T
        while k <= bins:
            if step <= limit and t % (1 << (bins - k)) == 0:
                return k, step
            step = step * scalar(0.5)
            k += 1
        return k, step

    @wp.kernel(module=module)
    def open_block(s: Fields):
        """Start of a block (all particles synchronised at tick 0, just evaluated): each particle's
        bin from its limit, its h and density as the base of their prediction, its opening half kick
        (its weight in kick_open, none closing, nothing owed yet by the pair kicks, pairs/pair_kicks.py).
        With split gravity (F = hydro + g_old) the block's whole opening gravity kick T/2 g_old
        is given here: v_i += dt_i/2 F_i + (T/2 - dt_i/2) g_old."""
        i = wp.tid()
        bins = s.bins
        s.h_eval[i] = s.h[i]
        s.density_eval[i] = s.density[i]
        T = s.dt[0]
        k, step = bin_step(T, s.dt_limit[i], 0, bins)
        s.unfit[i] = scalar(0.0)
        if k > bins:
            s.unfit[i] = scalar(1.0)
            k = bins
            step = T / scalar(float(1 << bins))
        ticks = 1 << (bins - k)
        s.time_bin[i] = k
        s.tick_begin[i] = 0
        s.tick_end[i] = ticks
        s.tick_end_value[i] = scalar(float(ticks))
        half = scalar(0.5) * step
        s.kick_close[i] = scalar(0.0)
        s.kick_open[i] = half
        for c in range(3, 7):
            s.Y[i, c] = s.Y[i, c] + half * s.F[i, c]
            s.pending[i, c] = scalar(0.0)
        if wp.static(SPLIT):
            rest = scalar(0.5) * T - half
            for c in range(3, 6):
                s.Y[i, c] = s.Y[i, c] + rest * s.G[i, c]

    @wp.kernel(module=module)
    def drift_all(Y: wp.array2d(dtype=scalar), ticks: wp.array(dtype=wp.int32), tick_dt: wp.array(dtype=scalar)):
        """x_i += (t_next - t_now) v_i for every particle (ticks = [t_now, t_next])."""
        i = wp.tid()
        span = scalar(float(ticks[1] - ticks[0])) * tick_dt[0]
        for c in range(3):
            Y[i, c] = Y[i, c] + span * Y[i, c + 3]

    @wp.kernel(module=module)
    def predict(s: Fields):
        """The state every particle has at t_next = ticks[1] (module docstring), active_i = 1 for
        the particles whose step ends there, and no wake-up request yet (wake_i = -1).

        With adaptive h (``predict_h``), an inactive particle's h and density follow its last
        evaluation's div v (dh/dt = h div v / d, drho/dt = -rho div v; Springel 2005, sec. 4):
            h_i = h_i,eval exp(div v_i (t - t_eval) / d),  rho_i = rho_i,eval exp(-div v_i (t - t_eval))
        with t_eval = tick_begin_i, so its neighbours see its support and density where it is now;
        an active particle starts its Newton solve for h from its last prediction.

        No particle is marked yet as an active one's neighbour (halo_i = 0, pairs/pair_kicks.py).

        With split gravity the velocity holds the block's whole opening gravity kick T/2 g_old
        from the block's start (2^B ticks), where held gravity would have given g_old t by time t;
        the particles are predicted with the velocity they would have with held gravity,
            v_i(t) = v_i,1/2 + lag F_i - (T/2 - t) g_old,i - lag g_old,i
        (F_i = hydro + g_old), so that the pressure, viscosity and energy terms do not see the early
        kick as a velocity jump between particles in different bins (measured on a relaxed planet:
        over 10 dynamical times an energy error 3.5x smaller than predicting with the hydrodynamic
        derivative alone, 3.0e-4 against 1.0e-3 of |E_grav|). At the
        block's end (t = T) this is v + lag F + (T/2 - lag) g_old, the closing kick with g_old
        standing in for g_new, not yet evaluated; for a particle in bin 0 exactly the global step's
        prediction."""
        i = wp.tid()
        s.wake[i] = -1
        s.halo[i] = scalar(0.0)
        t = s.ticks[1]
        tick_dt = s.tick_dt[0]
        zero = scalar(0.0)
        s.active[i] = zero
        if s.tick_end[i] == t:
            s.active[i] = scalar(1.0)
        elif wp.static(PREDICT_H):
            growth = s.div_v[i] * (scalar(float(t - s.tick_begin[i])) * tick_dt)
            s.h[i] = s.h_eval[i] * wp.exp(growth / scalar(float(DIM)))
            s.density[i] = s.density_eval[i] * wp.exp(-growth)
        # t - t_mid in time: (2 t - tick_begin - tick_end) ticks / 2
        lag = scalar(float(2 * t - s.tick_begin[i] - s.tick_end[i])) * (scalar(0.5) * tick_dt)
        for c in range(3):
            s.Y_pred[i, c] = s.Y[i, c]
        for c in range(3, 7):
            s.Y_pred[i, c] = s.Y[i, c] + lag * s.F[i, c]
        if wp.static(SPLIT):
            # v + lag F + (t - T/2 - lag) g_old (docstring)
            end_tick = 1 << s.bins
            rest = scalar(float(t)) * tick_dt - scalar(0.5) * (scalar(float(end_tick)) * tick_dt) - lag
            for c in range(3, 6):
                s.Y_pred[i, c] = s.Y_pred[i, c] + rest * s.G[i, c]

    @wp.kernel(module=module)
    def close(s: Fields):
        """For each active particle: its new h and density as the base of their prediction, the
        closing half kick with its new derivative, then (unless the
        block ends here) its tentative next bin, the largest step its new limit allows that is
        synchronised at this tick (a step grows only where the coarser bin starts).
        step_done[i]: the step that ended here (0 for the inactive particles).
        With block gravity, at the block's end (every particle active, F = hydro + g_new, G_new)
        the closing kick is the one with g_old plus T/2 (g_new - g_old):
            v_i += dt_i/2 (F_i - g_new + g_old) + T/2 (g_new - g_old)
                 = dt_i/2 F_i + (T/2 - dt_i/2)(g_new - g_old).
        With split gravity a closing kick within the block is hydrodynamic alone,
        v_i += dt_i/2 (F_i - g_old), and the one at the block's end gives the block's closing gravity
        kick T/2 g_new whole: v_i += dt_i/2 F_i + (T/2 - dt_i/2) g_new (F_i = hydro + g_new)."""
        i = wp.tid()
        T = s.dt[0]
        bins = s.bins
        if s.active[i] == scalar(0.0):
            s.step_done[i] = scalar(0.0)
            return
        s.h_eval[i] = s.h[i]
        s.density_eval[i] = s.density[i]
        t = s.ticks[1]
        step = scalar(float(s.tick_end[i] - s.tick_begin[i])) * s.tick_dt[0]
        s.step_done[i] = step
        half = scalar(0.5) * step
        s.kick_close[i] = half  # the pair kicks' weights (pairs/pair_kicks.py): reopen sets kick_open
        s.kick_open[i] = scalar(0.0)
        for c in range(3, 7):
            s.Y[i, c] = s.Y[i, c] + half * s.F[i, c]
        s.tick_begin[i] = t
        if t == (1 << bins):
            if wp.static(BLOCK_GRAVITY):
                rest = scalar(0.5) * T - half
                for c in range(3, 6):
                    if wp.static(SPLIT):
                        s.Y[i, c] = s.Y[i, c] + rest * s.G_new[i, c]
                    else:
                        s.Y[i, c] = s.Y[i, c] + rest * (s.G_new[i, c] - s.G[i, c])
            return
        if wp.static(SPLIT):
            for c in range(3, 6):
                s.Y[i, c] = s.Y[i, c] - half * s.G[i, c]
        k, step = bin_step(T, s.dt_limit[i], t, bins)
        if k > bins:
            s.unfit[i] = scalar(1.0)
            k = bins
        s.time_bin[i] = k

    @wp.kernel(module=module)
    def reopen(s: Fields):
        """After the limiter pass (kernels/pairs/limiter.py), unless the block ends here:

        active i: final bin max(tentative, floor_i) (finer bins are synchronised wherever coarser
            ones are), its step's end tick and its opening half kick;
        inactive j woken into bin w > k_j: its step is cut to end at the next tick of bin w, and the
            half kick and the drift it had are corrected to the shorter step (Durier & Dalla Vecchia
            2012): with a = its derivative at tick_begin, dt_old and dt_new its step before and after,
                dv = (dt_new - dt_old)/2 a,   v += dv,   x += dv (t - tick_begin),
            which is the state it would have had with dt_new from the start.
            With pair kicks the hydrodynamic part of that opening kick was shared
            with its neighbours, pair by pair (pairs/pair_kicks.py), and is left as it was, so that
            the pairs' impulses stay equal and opposite; only the block's gravity G it holds
            (block gravity) is corrected, so that its gravity impulse over the block stays
            T/2 (g_old + g_new).
            With split gravity the kicks within the block are hydrodynamic alone (F - g_old), and
            a woken particle's gravity, given at the block's ends, needs no correction."""
        i = wp.tid()
        bins = s.bins
        t = s.ticks[1]
        if t == (1 << bins):
            return
        dt0 = s.tick_dt[0]
        zero = scalar(0.0)
        if s.active[i] != zero:
            k = wp.max(s.time_bin[i], s.bin_floor[i])
            span = 1 << (bins - k)
            s.time_bin[i] = k
            s.tick_end[i] = t + span
            s.tick_end_value[i] = scalar(float(t + span))
            half = scalar(0.5) * (scalar(float(span)) * dt0)
            s.kick_open[i] = half
            for c in range(3, 7):
                s.Y[i, c] = s.Y[i, c] + half * s.F[i, c]
            if wp.static(SPLIT):
                for c in range(3, 6):
                    s.Y[i, c] = s.Y[i, c] - half * s.G[i, c]
            return
        w = s.wake[i]
        if w <= s.time_bin[i]:
            return
        span = 1 << (bins - w)
        new_end = (t // span + 1) * span
        if new_end >= s.tick_end[i]:
            return
        change = scalar(0.5) * (scalar(float(new_end - s.tick_end[i])) * dt0)
        elapsed = scalar(float(t - s.tick_begin[i])) * dt0
        for c in range(3):
            a = s.F[i, c + 3]
            if wp.static(PAIR_KICKS):  # split gravity comes only with pairwise kicks (scene.py)
                a = zero
                if wp.static(BLOCK_GRAVITY and not SPLIT):
                    a = s.G[i, c + 3]
            dv = change * a
            s.Y[i, c + 3] = s.Y[i, c + 3] + dv
            s.Y[i, c] = s.Y[i, c] + dv * elapsed
        if wp.static(not PAIR_KICKS):
            s.Y[i, 6] = s.Y[i, 6] + change * s.F[i, 6]
        s.time_bin[i] = w
        s.tick_end[i] = new_end
        s.tick_end_value[i] = scalar(float(new_end))

    @wp.kernel(module=module)
    def clear_gravity(G: wp.array2d(dtype=scalar)):
        """g_i = 0 (columns 3-5 of G) before the gravity term adds into it."""
        i = wp.tid()
        for c in range(3, 6):
            G[i, c] = scalar(0.0)

    @wp.kernel(module=module)
    def add_gravity(F: wp.array2d(dtype=scalar), G: wp.array2d(dtype=scalar), active: wp.array(dtype=scalar)):
        """F_i += g_i (columns 3-5) for the active particles: their new hydrodynamic derivative plus
        the block's gravity."""
        i = wp.tid()
        if active[i] != scalar(0.0):
            for c in range(3, 6):
                F[i, c] = F[i, c] + G[i, c]

    @wp.kernel(module=module)
    def copy_gravity(src: wp.array2d(dtype=scalar), dst: wp.array2d(dtype=scalar)):
        """dst = src (columns 3-5): g of the block's end becomes the next block's g."""
        i = wp.tid()
        for c in range(3, 6):
            dst[i, c] = src[i, c]

    @wp.kernel(module=module)
    def gravity_time_step(
        h: wp.array(dtype=scalar), G: wp.array2d(dtype=scalar), c_gravity: scalar, dt_out: wp.array(dtype=scalar)
    ):
        """The longest block over which particle i's gravity may stay frozen: C_grav sqrt(h_i / |g_i|)
        (``c_gravity`` = integrator.gravity_factor; the form of the force limit of
        reduce.courant_time_step with the gravitational acceleration alone, GADGET-2's criterion
        with the softening length h_i)."""
        i = wp.tid()
        hi = h[i]
        dt = scalar(1.0e30)
        g2 = G[i, 3] * G[i, 3] + G[i, 4] * G[i, 4] + G[i, 5] * G[i, 5]
        if g2 > scalar(0.0):
            dt = c_gravity * wp.sqrt(hi / wp.sqrt(g2))
        dt_out[i] = dt

    return TimeBinKernels(
        open_block, drift_all, predict, close, reopen, clear_gravity, add_gravity, copy_gravity, gravity_time_step
    )


@dataclass(frozen=True)
class TimeBinKernels:
    """The kernels of one :func:`timebin_kernels` option set."""

    open_block: wp.Kernel
    drift_all: wp.Kernel
    predict: wp.Kernel
    close: wp.Kernel
    reopen: wp.Kernel
    clear_gravity: wp.Kernel
    add_gravity: wp.Kernel
    copy_gravity: wp.Kernel
    gravity_time_step: wp.Kernel
