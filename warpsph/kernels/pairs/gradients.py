"""Velocity gradients: the Balsara factor and the Cullen & Dehnen limiter (2-D and 3-D scenes; in
1-D there is no curl and no shear, and both are 1). One pass over r < support h_i:

V_ab = -1/(Omega_i rho_i) sum_j m_j (v_i - v_j)_a d_b W_ij(h_i) (Price 2012 eq. 45 with the grad-h
factor), div v = tr V, curl v from its antisymmetric part, S = its symmetric traceless part (over
the first d axes).
  balsara_i = |div v| / (|div v| + |curl v| + 1e-4 c_i/h_i)   (Balsara 1995)
  limiter_i = |2(1-R_i)^4 div v|^2 / (|2(1-R_i)^4 div v|^2 + tr(S S^T))    (Cullen & Dehnen 2010
              eq. 18), R_i = 1/rho_i sum_j sign(div v_j) m_j W_ij with the div v of the previous
              step (div_old); 1 where both terms vanish
The candidates are the particles themselves in the plain grid's order (neighbour_loop.py with
cell_ordered off): a PairPass (pass_kernel.py).
"""

import functools

import warp as wp

from ..smoothing import kernel_grad_w_k, kernel_w_k, support_factor
from .pass_kernel import PairPass, Traversal, pass_kernel, skip_inactive
from .structs import neighbours, particles, vector_type


@functools.cache
def gradient_context(scalar):
    P = particles(scalar)

    @wp.struct
    class GradientContext:
        p: P
        div_old: wp.array(dtype=scalar)  # div v of the previous step
        balsara: wp.array(dtype=scalar)  # out
        limiter: wp.array(dtype=scalar)  # out

    return GradientContext


@functools.cache
def _particle_i(scalar):
    vec = vector_type(scalar)

    @wp.struct
    class GradientParticle:
        i: int
        vi: vec
        hi: scalar
        support_h: scalar  # support radius / h
        support: scalar  # support h_i

    return GradientParticle


@functools.cache
def _sums(scalar):
    @wp.struct
    class GradientSums:
        V: wp.types.matrix((3, 3), scalar)  # -sum_j m_j v_ij (x) grad W_ij(h_i), before 1/(Omega rho)
        R: scalar  # sum_j sign(div v_j) m_j W_ij

    return GradientSums


@functools.cache
def velocity_gradients_kernel(scheme, scalar):
    vec = vector_type(scalar)
    KIND, DIM = scheme.kernel, scheme.dimension
    Particle, Sums, Context = _particle_i(scalar), _sums(scalar), gradient_context(scalar)

    @wp.func
    def pair(c: Context, me: Particle, acc: Sums, j: int, dx: vector_type(scalar), hj: scalar):
        r = wp.length(dx)
        if r < me.support:
            one = scalar(1.0)
            mj = c.p.mass[j]
            sgn = one
            if c.div_old[j] < scalar(0.0):
                sgn = -one
            acc.R += sgn * mj * kernel_w_k(KIND, r, me.hi, DIM)
            if j != me.i:
                vij = me.vi - vec(c.p.Y[j, 3], c.p.Y[j, 4], c.p.Y[j, 5])
                acc.V -= mj * wp.outer(vij, kernel_grad_w_k(KIND, dx, r, me.hi, DIM))
        return acc

    @wp.func
    def init(c: Context, i: int, part: int):
        p = c.p
        hi = p.h[i]
        me = Particle()
        me.i = i
        me.hi = hi
        me.support_h = support_factor(KIND, hi)
        me.support = me.support_h * hi
        vi = vec(p.Y[i, 3], p.Y[i, 4], p.Y[i, 5])
        me.vi = vi
        sums = Sums()
        sums.V = wp.outer(vi - vi, vi - vi)
        sums.R = scalar(0.0)
        return me, sums

    @wp.func
    def end(c: Context, nb: neighbours(scalar), me: Particle, sums: Sums):
        p = c.p
        i, hi = me.i, me.hi
        zero = scalar(0.0)
        half = scalar(0.5)
        one = scalar(1.0)
        ci = p.sound_speed[i]
        rhoi = p.density[i]
        V = sums.V * (one / (p.omega[i] * rhoi))
        R = sums.R / rhoi
        div = zero
        for a in range(DIM):
            div += V[a, a]
        curl = vec(V[2, 1] - V[1, 2], V[0, 2] - V[2, 0], V[1, 0] - V[0, 1])
        shear = zero
        d = scalar(float(DIM))
        for a in range(DIM):
            for b in range(DIM):
                s_ab = half * (V[a, b] + V[b, a])
                if a == b:
                    s_ab = s_ab - div / d
                shear += s_ab * s_ab
        f = one
        if wp.static(DIM > 1):
            f = wp.abs(div) / (wp.abs(div) + wp.length(curl) + scalar(0.0001) * ci / hi)
        q = one - R
        q2 = q * q
        lim_div = scalar(2.0) * q2 * q2 * div
        lim = one
        if lim_div * lim_div + shear > zero:
            lim = lim_div * lim_div / (lim_div * lim_div + shear)
        c.balsara[i] = f
        c.limiter[i] = lim

    traversal = Traversal.of(scheme, pair_support=False, cell_ordered=False)
    return pass_kernel(
        PairPass(
            "velocity_gradients", Context, scalar, traversal, init, end, pair=pair, skip=skip_inactive(scheme, scalar)
        )
    )
