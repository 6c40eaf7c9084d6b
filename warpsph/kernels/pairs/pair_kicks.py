"""Pairwise hydrodynamic kicks of individual time steps (``integrator.hydro_kicks: pairwise``).

With each particle kicking with its own summed force on its own steps (timebins.py), a pair
(i, j) in different bins exchanges its impulse on two time grids, m_i sum_n a_ij(t_n) dt_i on
i's and m_j sum_m a_ji(t_m) dt_j on j's, which do not cancel: momentum and angular momentum
drift. Here each pair's impulse is the same for both members (equal and opposite), summed over
the pair's own events, an event being a tick where either member's step ends or starts. At an
event t the pair's kick-drift-kick weight is the half interval back to the pair's previous
event plus the half interval on to its next one:

    W_ij = min(c_i, c_j) + min(o_i, o_j)

c_i = half of the step of i that ends at t, o_i = half of the one that starts there, for an
active i (0 at the block's end for o, at its start for c). An inactive member's current step
spans the pair's interval on both sides (with power-of-two bins the finer member's ticks are a
subset of the coarser's), so it does not bound W: W_ij = c_i + o_i for an inactive j.

The particles keep their own kicks, (c_i + o_i) F_i with F_i the sum over all their pairs
(timebins.close, reopen, open_block): pressure and gravity stay balanced at every kick, as in
the own-force scheme. This pass, after the limiter has fixed the new bins, works out what each
pair owes its members beyond those kicks, each thread writing only its own row (a gather: the
result does not depend on thread order or count):

    active i, active j:   (min(c_i, c_j) - c_i) a_ij  given now (the step that ended),
                          (min(o_i, o_j) - o_i) a_ij  owed          (nonzero only where bins differ)
    inactive i next to an active j (a "halo" particle the force pass marked):
                          (c_j + o_j) a_ij            owed

with a_ij, (de/dt)_ij the pair's terms exactly as the force pass sums them (forces.
force_pair_terms), at the same evaluation (the substep's predicted state, h, density and
switches), so the members' shares are equal and opposite to round-off. What is owed is
``pending`` and is given at the particle's next closing kick t, with the drift the particle
would have made had each kick dv_k been given when it was earned, at t_k: x += sum dv_k (t - t_k)
(from the sums of dv_k and dv_k t_k). At each block's end, where every particle closes,
everything is paid, and positions and velocities are those of kicks given at once: momentum
and the hydrodynamic pairs' angular momentum (central impulses at the members' positions) are
conserved to round-off at every synchronisation. Paying
the halo shares at once instead would kick a coarse particle by its fine neighbours' pressure in
instalments and by gravity in two halves, and the gas would fall and be stopped within every step
(measured: an energy drift 25x the own-force scheme's on a planet).

At a block's start (``own`` = 0) every particle is active and the pairs, evaluated at the
synchronised state (the state a checkpoint holds, so a resumed run repeats it), owe
sum_j min(o_i, o_j) a_ij less the hydrodynamic part of the opening kick o_i F_i just given.

The pair kicks carry the hydrodynamic (pressure, viscosity, conductivity) terms only; gravity
keeps its own scheme (timesteps.py, once per block). A woken particle (the limiter's wake-up)
keeps the single-particle correction of its opening kick, which is not shared.
"""

import functools

import warp as wp

from .forces import _particle_i, force_context, force_pair_terms
from .pass_kernel import PairPass, Traversal, pass_kernel
from .structs import neighbours, particles, vector_type


@functools.cache
def pair_kick_context(scalar):
    @wp.struct
    class PairKickContext:
        p: particles(scalar)  # the particle fields of the evaluation (the force pass's f.p)
        f: force_context(scalar)  # the force pass's struct (its particle fields, coefficients, halo marks)
        kick_close: wp.array(dtype=scalar)  # c_i: half the step of i that ended at this tick (0: none)
        kick_open: wp.array(dtype=scalar)  # o_i: half the step of i that starts at this tick (0: none)
        Y: wp.array2d(dtype=scalar)  # the state rows the kicks go into (not the evaluation's)
        pending: wp.array2d(
            dtype=scalar
        )  # owed at i's next closing kick: kicks (columns 3-6) and sum of kick x time earned (0-2)
        ticks: wp.array(dtype=wp.int32)  # [t_now, t_next] of the substep (the kicks are at t_next)
        tick_dt: wp.array(dtype=scalar)
        F: wp.array2d(dtype=scalar)  # each particle's derivative of its last evaluation (its own kicks)
        G: wp.array2d(dtype=scalar)  # the block's gravity in F (columns 3-5), if held per block
        block_gravity: int
        own: int  # 1: within a block; 0: at its start (the opening kicks only, nothing closed)

    return PairKickContext


@functools.cache
def _me(scalar):
    @wp.struct
    class KickParticle:
        f: _particle_i(scalar)  # i as the force pass sees it
        active: int
        c: scalar
        o: scalar

    return KickParticle


@functools.cache
def _sums(scalar):
    vec = vector_type(scalar)

    @wp.struct
    class KickSums:
        dv_now: vec  # velocity kick given now
        de_now: scalar  # energy kick given now
        dv_later: vec  # owed at i's next closing kick
        de_later: scalar

    return KickSums


@functools.cache
def pair_kicks_kernel(scheme, scalar):
    """The pair-kick pass (module docstring) of ``scheme`` in precision ``scalar``."""
    COND = scheme.conductivity
    vec = vector_type(scalar)
    Me, Sums, Context = _me(scalar), _sums(scalar), pair_kick_context(scalar)
    terms, particle_i = force_pair_terms(scheme, scalar)

    @wp.func
    def pair(k: Context, me: Me, acc: Sums, j: int, dx: vector_type(scalar), hj: scalar):
        zero = scalar(0.0)
        r2 = wp.dot(dx, dx)
        fi = me.f
        if j != fi.i and r2 < wp.max(fi.s_i2, fi.support_h * fi.support_h * hj * hj):
            if k.f.p.active[j] != zero:
                # what the pair still owes i, per unit of a_ij: now (closing parts) and at i's
                # next closing kick (opening parts; an inactive i's whole share)
                w_now = zero
                w_later = k.kick_close[j] + k.kick_open[j]
                if me.active != 0:
                    own = scalar(float(k.own))
                    w_now = wp.min(me.c, k.kick_close[j]) - own * me.c
                    w_later = wp.min(me.o, k.kick_open[j]) - own * me.o
                if w_now != zero or w_later != zero:
                    t = terms(k.f, fi, j, dx, r2, hj)
                    dacc = t.acc
                    dedt = t.dedt
                    if wp.static(COND):
                        dedt = dedt + t.conduction
                    acc.dv_now += w_now * dacc
                    acc.de_now += w_now * dedt
                    acc.dv_later += w_later * dacc
                    acc.de_later += w_later * dedt
        return acc

    @wp.func
    def skip(k: Context, i: int):
        """Inactive, and no active neighbour: nothing to exchange."""
        out = False
        if k.p.active[i] == scalar(0.0):
            out = k.f.halo[i] == scalar(0.0)
        return out

    @wp.func
    def init(k: Context, i: int, part: int):
        zero = scalar(0.0)
        me = Me()
        me.active = int(0)
        if k.p.active[i] != zero:
            me.active = 1
        me.f = particle_i(k.f, i)
        me.c = k.kick_close[i]
        me.o = k.kick_open[i]
        acc = Sums()
        acc.dv_now = vec(zero, zero, zero)
        acc.de_now = zero
        acc.dv_later = vec(zero, zero, zero)
        acc.de_later = zero
        return me, acc

    @wp.func
    def centre(me: Me):
        return me.f.i, me.f.hi, me.f.support_h

    @wp.func
    def end(k: Context, nb: neighbours(scalar), me: Me, acc: Sums):
        i = me.f.i
        zero = scalar(0.0)
        t = scalar(float(k.ticks[1])) * k.tick_dt[0]  # the time of this tick within the block
        if me.active == 0:  # a halo particle: owed until its next closing kick
            for c in range(3):
                k.pending[i, c + 3] = k.pending[i, c + 3] + acc.dv_later[c]
                k.pending[i, c] = k.pending[i, c] + acc.dv_later[c] * t
            k.pending[i, 6] = k.pending[i, 6] + acc.de_later
        elif k.own == 0:
            # a block's start (t = 0): the opening kick o_i F_i was given (timebins.open_block);
            # the pairs owe sum_j min(o_i, o_j) a_ij (at the synchronised state) less its
            # hydrodynamic part
            for c in range(3):
                hydro = k.F[i, c + 3]
                if k.block_gravity != 0:
                    hydro = hydro - k.G[i, c + 3]
                k.pending[i, c + 3] = acc.dv_later[c] - me.o * hydro
                k.pending[i, c] = zero
            k.pending[i, 6] = acc.de_later - me.o * k.F[i, 6]
        else:
            # i's closing kick: what the pairs owed it over the step that ended, with the drift it
            # would have made had each kick dv_k been given when earned, at t_k: sum dv_k (t - t_k);
            # and this tick's closing parts. The opening parts are owed from now on.
            for c in range(3):
                owed = k.pending[i, c + 3]
                k.Y[i, c] = k.Y[i, c] + (owed * t - k.pending[i, c])
                k.Y[i, c + 3] = k.Y[i, c + 3] + (owed + acc.dv_now[c])
                k.pending[i, c + 3] = acc.dv_later[c]
                k.pending[i, c] = acc.dv_later[c] * t
            k.Y[i, 6] = k.Y[i, 6] + (k.pending[i, 6] + acc.de_now)
            k.pending[i, 6] = acc.de_later

    traversal = Traversal.of(scheme, pair_support=True)  # the force pass's
    return pass_kernel(
        PairPass("pair_kicks", Context, scalar, traversal, init, end, pair=pair, skip=skip, centre=centre)
    )
