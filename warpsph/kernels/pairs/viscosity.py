"""Artificial viscosity Pi_ij of one approaching pair, for the scheme's form, switch and Balsara factor.

form monaghan (docs/physics.md eqs. 10-12):
    phi_ij = h_ij v_ij.x_ij / (r^2 + (eps h_ij)^2),  Pi_ij = (-alpha_ij cbar phi + beta_ij phi^2) / rhobar
form signal_velocity (Monaghan 1997; GADGET-2, Springel 2005 eq. 14):
    w_ij = v_ij.x_ij / r,  v_sig = c_i + c_j - beta_ij w_ij,  Pi_ij = -1/2 alpha_ij v_sig w_ij / rhobar
Both act on approaching pairs only (v_ij.x_ij < 0). The sound speed inside Pi is visc_c_factor c
(the report's sqrt((gamma-1)e) is c/sqrt(gamma), eq. 13). With a viscosity switch alpha_ij is
the mean of the particles' alpha and beta_ij = beta alpha_ij / alpha (alpha is then alpha_max);
with the Balsara factor both are multiplied by (f_i + f_j)/2 (Balsara 1995).
"""

from typing import Any

import warp as wp


def viscosity_term(form: int, switch: bool, balsara: bool):
    """``pi_ij(c, me, j, vdotx, r, hij, rhoj) -> (Pi_ij, signal_ij)`` for an approaching pair:
    the signal is -phi_ij (monaghan) or -w_ij (signal_velocity), for the time-step limit."""

    @wp.func
    def pi_ij(c: Any, me: Any, j: int, vdotx: Any, r: Any, hij: Any, rhoj: Any):
        half = type(r)(0.5)
        alpha_ij = c.alpha
        beta_ij = c.beta
        if wp.static(switch):
            alpha_ij = half * (me.alpha_i + c.alpha_particle[j])
            beta_ij = c.beta * alpha_ij / c.alpha
        if wp.static(balsara):
            f_ij = half * (me.balsara_i + c.balsara[j])
            alpha_ij = alpha_ij * f_ij
            beta_ij = beta_ij * f_ij
        if wp.static(form == 0):
            eps_h = c.visc_eps * hij
            phi = hij * vdotx / (r * r + eps_h * eps_h)
            cbar = half * (me.ci + c.p.sound_speed[j] * c.visc_c_factor)
            rhobar = half * (me.rhoi + rhoj)
            return (-alpha_ij * cbar * phi + beta_ij * phi * phi) / rhobar, -phi
        else:
            w = vdotx / r
            v_sig = me.ci + c.p.sound_speed[j] * c.visc_c_factor - beta_ij * w
            rhobar = half * (me.rhoi + rhoj)
            return -half * alpha_ij * v_sig * w / rhobar, -w

    return pi_ij
