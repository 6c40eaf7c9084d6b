"""Artificial thermal conductivity (Price 2008): the de_i/dt term of one pair.

    de_i/dt += sum_j m_j alpha_u v_sig^u (e_i - e_j) F_ij / rhobar,   F_ij = r_hat . gW (<= 0)

with gW the pair's symmetric kernel gradient (the one the pressure force uses) and
v_sig^u = sqrt(|p_i - p_j| / rhobar) (signal pressure) or |v_ij . r_hat| (signal velocity,
Wadsley et al. 2008). The pair term is antisymmetric, so total energy is conserved exactly.

This is the pattern of an optional pair term: its own file, a factory specialised by the scheme
(here the signal), called by the force kernel only when the scheme has the term
(forces.py: ``if wp.static(scheme.conductivity)``), its coefficient in the force context.
"""

from typing import Any

import warp as wp

from warpsph.config.scheme import CONDUCTIVITY_SIGNALS


def conductivity_term(signal: int):
    """``de_ij(c, me, j, vdotx, r, gw, dx, rhoj, mj)``: the pair's contribution to de_i/dt."""

    @wp.func
    def de_ij(c: Any, me: Any, j: int, vdotx: Any, r: Any, gw: Any, dx: Any, rhoj: Any, mj: Any):
        rhobar_u = type(r)(0.5) * (me.rhoi + rhoj)
        if wp.static(signal == CONDUCTIVITY_SIGNALS["pressure"]):
            v_u = wp.sqrt(wp.abs(me.p_i - c.p.pressure[j]) / rhobar_u)
        else:
            v_u = wp.abs(vdotx) / r
        F_ij = wp.dot(gw, dx) / r
        return mj * c.alpha_u * v_u * (me.ei - c.p.Y[j, 6]) * F_ij / rhobar_u

    return de_ij
