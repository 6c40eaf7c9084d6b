"""Pressure + viscosity (+ conductivity) forces and de/dt: the force kernel of a scheme.

With P = p/rho^2 and h_ij = (h_i + h_j)/2, constant h (the report's scheme, docs/physics.md eqs. 9, 14):
    dv_i/dt = -sum_j m_j (P_i + P_j + Pi_ij) grad_i W_ij(h_ij)                        (9)
    de_i/dt = 1/2 sum_j m_j (P_i + P_j + Pi_ij) v_ij . grad_i W_ij(h_ij)              (14)
adaptive h with the grad-h terms (Springel & Hernquist 2002; Price 2012 eqs. 35, 39):
    dv_i/dt = -sum_j m_j [P_i/Omega_i gW(h_i) + P_j/Omega_j gW(h_j) + Pi_ij gWbar]
    de_i/dt = P_i/Omega_i sum_j m_j v_ij . gW(h_i) + 1/2 sum_j m_j Pi_ij v_ij . gWbar
  with gWbar = (gW(h_i) + gW(h_j))/2. Pi_ij: viscosity.py; conductivity: conductivity.py.
A viscosity switch (and individual time steps, for the prediction of h) also needs, from the same pairs,
    div v_i = -1/(Omega_i rho_i) sum_j m_j v_ij . gW   (gW(h_i), or gW(h_ij) for constant h)
    v_signal_i = max_j (c_i + c_j)/2 - min(0, v_ij . r_hat)   (adiabatic c; Cullen & Dehnen 2010)
Pairs interact where r < support max(h_i, h_j); the query reaches support h_max (a device
scalar), or support reach_i with the reach bound, or the h levels (neighbour_loop.py).
Gather form: thread i writes only row F[i], so the result does not depend on thread order.
(With pairwise kicks it also sets halo_j = 1 for its inactive neighbours: every writer writes
the same value, so the marks do not depend on thread order either. With the pair list of the
limiter, pair_list.py, it records the j of row i in pair_list[i] and their count in pair_count[i].)
"""

import functools

import warp as wp

from ..smoothing import kernel_grad_w_k, kernel_norm, kernel_shape_df_over_R, support_factor
from .conductivity import conductivity_term
from .pair_list import record_pair
from .pass_kernel import PairPass, Traversal, pass_kernel, skip_inactive
from .structs import neighbours, particles, vector_type
from .viscosity import viscosity_term


@functools.cache
def force_context(scalar):
    """What the force pair function reads besides particle i: the particle fields, the
    coefficients and the optional terms' arrays (unset when the scheme has no such term)."""
    P = particles(scalar)

    @wp.struct
    class ForceContext:
        p: P
        alpha: scalar  # alpha_Pi (alpha_max with a switch)
        beta: scalar
        visc_eps: scalar  # eps of docs/physics.md eq. 11
        visc_c_factor: scalar  # c in Pi = visc_c_factor x the adiabatic c
        alpha_u: scalar  # conductivity coefficient
        alpha_particle: wp.array(dtype=scalar)  # switch: alpha_i
        balsara: wp.array(dtype=scalar)  # Balsara factor f_i
        viscous_phi_max: wp.array(dtype=scalar)  # out: max_j -phi_ij (time-step limit)
        div_v: wp.array(dtype=scalar)  # out (switch): div v_i
        v_signal: wp.array(dtype=scalar)  # out (switch): v_signal_i
        halo: wp.array(dtype=scalar)  # out (pairwise kicks): 1 for an inactive particle an active one met
        pair_list: wp.array2d(dtype=wp.int32)  # out (pair list, pair_list.py): the j of each active i
        pair_count: wp.array(dtype=wp.int32)  # out (pair list): how many pairs i has (above capacity: incomplete)
        F: wp.array2d(dtype=scalar)  # out: the rows F[i] = dY_i/dt (x', v', e')

    return ForceContext


@functools.cache
def _particle_i(scalar):
    vec = vector_type(scalar)

    @wp.struct
    class ForceParticle:
        i: int
        vi: vec
        hi: scalar
        rhoi: scalar
        P_i: scalar  # p_i / rho_i^2
        P_i_omega: scalar  # P_i / Omega_i
        grad_factor_i: scalar  # grad W(h_i) = dx grad_factor_i f'(R)/R, R = r/h_i (docs/physics.md eq. 2)
        inv_hi: scalar
        norm_unit: scalar  # sigma_d (W = sigma_d f(R) / h^d)
        ci: scalar  # sound speed inside Pi
        c_adiabatic: scalar
        alpha_i: scalar
        balsara_i: scalar
        ei: scalar
        p_i: scalar
        support_h: scalar  # support radius / h
        s_i2: scalar  # (support h_i)^2

    return ForceParticle


@functools.cache
def _sums(scalar):
    vec = vector_type(scalar)

    @wp.struct
    class ForceSums:
        acc: vec
        dedt: scalar
        max_phi: scalar
        div_sum: scalar
        vsig_i: scalar

    return ForceSums


@functools.cache
def _listed_sums(scalar):
    """The sums of a scheme with the pair list (pair_list.py): ForceSums and the pair count, so
    that schemes without the list carry no counter."""
    vec = vector_type(scalar)

    @wp.struct
    class ListedForceSums:
        acc: vec
        dedt: scalar
        max_phi: scalar
        div_sum: scalar
        vsig_i: scalar
        listed: int

    return ListedForceSums


@functools.cache
def force_pair(scalar):
    """What one pair (i, j) adds to particle i (force_pair_terms' ``terms``), by name."""
    vec = vector_type(scalar)

    @wp.struct
    class ForcePair:
        acc: vec  # dv_i/dt
        dedt: scalar  # de_i/dt without the conductivity
        conduction: scalar  # the conductivity's de_i/dt
        signal: scalar  # the viscous signal -phi_ij (0 if not approaching)
        div: scalar  # the div v sum's term
        v_signal: scalar  # the signal-velocity candidate (below any v_signal where it does not apply)

    return ForcePair


@functools.cache
def force_pair_terms(scheme, scalar):
    """The pieces of the force loop of ``scheme`` in precision ``scalar`` that the pair-kick pass
    of individual time steps (pair_kicks.py) shares: ``(terms, particle_i)``; both traverse
    ``Traversal.of(scheme, pair_support=True)``.

    ``particle_i(c, i)`` fills i's struct, ``terms(c, me, j, dx, r2, h_j)`` is what the pair adds
    to i (a ``force_pair`` struct)."""
    KIND, DIM = scheme.kernel, scheme.dimension
    GRAD_H, SWITCH, BALSARA, COND = scheme.adaptive_h, scheme.switch != 0, scheme.balsara, scheme.conductivity
    vec = vector_type(scalar)
    Particle = _particle_i(scalar)
    viscosity = viscosity_term(scheme.viscosity_form, SWITCH, BALSARA)
    conductivity = conductivity_term(scheme.conductivity_signal)
    Pair = force_pair(scalar)

    @wp.func
    def terms(c: force_context(scalar), me: Particle, j: int, dx: vector_type(scalar), r2: scalar, hj: scalar):
        """What the pair (i, j), r < support max(h_i, h_j), adds to particle i (force_pair)."""
        zero = scalar(0.0)
        half = scalar(0.5)
        p = c.p
        r = wp.sqrt(r2)
        vj = vec(p.Y[j, 3], p.Y[j, 4], p.Y[j, 5])
        vij = me.vi - vj
        hij = half * (me.hi + hj)
        rhoj = p.density[j]
        P_j = p.p_over_rho2[j]
        visc = zero
        signal = zero
        vdotx = wp.dot(vij, dx)
        if vdotx < zero:
            visc, signal = viscosity(c, me, j, vdotx, r, hij, rhoj)
        mj = p.mass[j]
        gw = dx
        dacc = vec(zero, zero, zero)
        dedt = zero
        div = zero
        if wp.static(not GRAD_H):
            if hj == me.hi:
                gw = dx * (me.grad_factor_i * kernel_shape_df_over_R(KIND, DIM, r * me.inv_hi))
            else:
                gw = kernel_grad_w_k(KIND, dx, r, hij, DIM)
            coef = me.P_i + P_j + visc
            dacc = -((mj * coef) * gw)
            dedt = half * mj * coef * wp.dot(vij, gw)
            div = mj * wp.dot(vij, gw)
        else:
            # grad W(h_i), grad W(h_j) (docs/physics.md eq. 2) with the constants of h_i per thread and
            # one division for h_j
            gwi = dx * (me.grad_factor_i * kernel_shape_df_over_R(KIND, DIM, r * me.inv_hi))
            inv_hj = scalar(1.0) / hj
            gf_j = me.norm_unit * inv_hj * inv_hj * inv_hj
            if wp.static(DIM >= 2):
                gf_j = gf_j * inv_hj
            if wp.static(DIM == 3):
                gf_j = gf_j * inv_hj
            gwj = dx * (gf_j * kernel_shape_df_over_R(KIND, DIM, r * inv_hj))
            gw = half * (gwi + gwj)
            dacc = -(mj * (me.P_i_omega * gwi + (P_j / p.omega[j]) * gwj + visc * gw))
            dedt = mj * (me.P_i_omega * wp.dot(vij, gwi) + half * visc * wp.dot(vij, gw))
            div = mj * wp.dot(vij, gwi)
        vsig = scalar(-1.0e30)
        if wp.static(SWITCH):
            if r > zero:
                vsig = half * (me.c_adiabatic + p.sound_speed[j]) - wp.min(zero, vdotx / r)
        dcond = zero
        if wp.static(COND):
            if r > zero:
                dcond = conductivity(c, me, j, vdotx, r, gw, dx, rhoj, mj)
        out = Pair()
        out.acc = dacc
        out.dedt = dedt
        out.conduction = dcond
        out.signal = signal
        out.div = div
        out.v_signal = vsig
        return out

    @wp.func
    def particle_i(c: force_context(scalar), i: int):
        p = c.p
        me = Particle()
        me.i = i
        me.support_h = support_factor(KIND, c.alpha)
        me.vi = vec(p.Y[i, 3], p.Y[i, 4], p.Y[i, 5])
        hi = p.h[i]
        me.hi = hi
        me.rhoi = p.density[i]
        me.P_i = p.p_over_rho2[i]
        me.P_i_omega = me.P_i / p.omega[i]
        me.grad_factor_i = kernel_norm(KIND, DIM, hi) / (hi * hi)
        me.inv_hi = scalar(1.0) / hi
        me.norm_unit = kernel_norm(KIND, DIM, scalar(1.0))
        me.ci = p.sound_speed[i] * c.visc_c_factor
        me.c_adiabatic = p.sound_speed[i]
        me.alpha_i = c.alpha
        if wp.static(SWITCH):
            me.alpha_i = c.alpha_particle[i]
        me.balsara_i = scalar(1.0)
        if wp.static(BALSARA):
            me.balsara_i = c.balsara[i]
        me.ei = p.Y[i, 6]
        me.p_i = p.pressure[i]
        me.s_i2 = me.support_h * me.support_h * hi * hi
        return me

    return terms, particle_i


@functools.cache
def forces_kernel(scheme, scalar):
    """The force kernel of ``scheme`` (scheme.HydroScheme) in precision ``scalar``."""
    SWITCH, COND = scheme.switch != 0, scheme.conductivity
    DIV_V = SWITCH or scheme.individual  # individual time steps: div v_i predicts h of inactive particles
    PAIR_KICKS = scheme.pair_kicks
    LIST = scheme.pair_list  # capacity of the pair list (pair_list.py), 0: none
    Particle, Context = _particle_i(scalar), force_context(scalar)
    Sums = _listed_sums(scalar) if LIST else _sums(scalar)
    vec = vector_type(scalar)
    terms, particle_i = force_pair_terms(scheme, scalar)

    @wp.func
    def pair(c: Context, me: Particle, acc: Sums, j: int, dx: vector_type(scalar), hj: scalar):
        r2 = wp.dot(dx, dx)  # tested squared: no square root for the candidates outside
        s_j2 = me.support_h * me.support_h * hj * hj
        if j != me.i and r2 < wp.max(me.s_i2, s_j2):
            t = terms(c, me, j, dx, r2, hj)
            acc.max_phi = wp.max(acc.max_phi, t.signal)
            acc.acc += t.acc
            acc.dedt += t.dedt
            if wp.static(DIV_V):
                acc.div_sum += t.div
            if wp.static(SWITCH):
                acc.vsig_i = wp.max(acc.vsig_i, t.v_signal)
            if wp.static(COND):
                if r2 > scalar(0.0):
                    acc.dedt += t.conduction
            if wp.static(PAIR_KICKS):
                if c.p.active[j] == scalar(0.0):
                    c.halo[j] = scalar(
                        1.0
                    )  # an inactive neighbour: it takes its share of the pair's impulse (pair_kicks.py)
            if wp.static(LIST > 0):
                acc.listed = record_pair(c.pair_list, me.i, acc.listed, j, LIST)
        return acc

    @wp.func
    def init(c: Context, i: int, part: int):
        me = particle_i(c, i)
        zero = scalar(0.0)
        sums = Sums()
        sums.acc = vec(zero, zero, zero)
        sums.dedt = zero
        sums.max_phi = zero
        sums.div_sum = zero
        sums.vsig_i = c.p.sound_speed[i]
        if wp.static(LIST > 0):
            sums.listed = 0
        return me, sums

    @wp.func
    def end(c: Context, nb: neighbours(scalar), me: Particle, sums: Sums):
        """Acceleration and de/dt of particle i (module docstring): row F[i]; viscous_phi_max[i]
        and, with a switch, div_v[i] and v_signal[i]."""
        i, F = me.i, c.F
        F[i, 0] = me.vi[0]
        F[i, 1] = me.vi[1]
        F[i, 2] = me.vi[2]
        F[i, 3] = sums.acc[0]
        F[i, 4] = sums.acc[1]
        F[i, 5] = sums.acc[2]
        F[i, 6] = sums.dedt
        c.viscous_phi_max[i] = sums.max_phi
        if wp.static(DIV_V):
            c.div_v[i] = -sums.div_sum / (c.p.omega[i] * me.rhoi)
        if wp.static(SWITCH):
            c.v_signal[i] = sums.vsig_i
        if wp.static(LIST > 0):
            c.pair_count[i] = sums.listed

    traversal = Traversal.of(scheme, pair_support=True)
    return pass_kernel(
        PairPass("hydro_forces", Context, scalar, traversal, init, end, pair=pair, skip=skip_inactive(scheme, scalar))
    )
