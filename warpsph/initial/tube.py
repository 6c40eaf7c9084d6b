"""1-D Riemann-problem tube: equal-mass particles spaced m/rho on each side (Liu & Liu 2003).

Left particles sit at x_lo + k dx_L (k = 0 .. n_L - 1), right ones at x0 + k dx_R (k = 1 .. n_R),
the layout of the lab and of Liu & Liu's shock tube: for 400 particles on [-0.6, 0.6], 320 left
spaced 0.001875 and 80 right spaced 0.0075, all of mass 0.001875.

``boundary: periodic`` places each side's particles cell-centred instead (x_lo + (k + 1/2) dx_L,
x0 + (k + 1/2) dx_R: each at the centre of its own m/rho, so no gap at the interface, as in
SWIFT's and PySPH's tubes), adds the mirror image x' = 2 x_hi - x of every particle (v' = -v) and
makes x periodic with period P = 2 (x_hi - x_lo): the box [x_lo, x_lo + P) holds the tube, then
the tube reversed, so there are two interfaces (x0 and its mirror 2 x_hi - x0), no ends, 2N
particles, and the tube's spacing across both joins.
"""

from __future__ import annotations

import numpy as np

from warpsph.config.params import RiemannTubeParams
from warpsph.config.scene import tube_counts
from warpsph.model.state import InitialParticles


def riemann_tube(init: RiemannTubeParams, gamma: float, smoothing_length: float | None) -> InitialParticles:
    lo, hi = init.x_range
    x0 = init.interface
    left, right = init.left, init.right
    n_left, n_right = tube_counts(init.x_range, x0, left.density, right.density, init.particles)
    total_mass = left.density * (x0 - lo) + right.density * (hi - x0)
    m = total_mass / (n_left + n_right)
    dx_left, dx_right = m / left.density, m / right.density
    periodic = init.boundary == "periodic"
    # free ends: the lab's layout; periodic: cell-centred (each particle at the centre of its m/rho)
    offset = 0.5 if periodic else 0.0
    x = np.concatenate(
        [lo + dx_left * (np.arange(n_left) + offset), x0 + dx_right * (np.arange(1, n_right + 1) - offset)]
    )
    n = len(x)
    is_left = np.arange(n) < n_left
    sign = np.ones(n)
    if periodic:
        x = np.concatenate([x, (2.0 * hi - x)[::-1]])  # the mirror image, in (x_hi, x_lo + P)
        is_left = np.concatenate([is_left, is_left[::-1]])
        sign = np.concatenate([sign, -sign])
        n = len(x)
    positions = np.zeros((n, 3))
    positions[:, 0] = x
    velocities = np.zeros((n, 3))
    velocities[:, 0] = sign * np.where(is_left, left.velocity, right.velocity)
    rho = np.where(is_left, left.density, right.density)
    p = np.where(is_left, left.pressure, right.pressure)
    e = p / ((gamma - 1.0) * rho)  # eq. (7)
    if smoothing_length is None:
        # adaptive h starts from 1.2 times the local spacing; the density loop refines it
        h = 1.2 * np.where(is_left, dx_left, dx_right)
    else:
        h = np.full(n, smoothing_length)
    return InitialParticles(
        positions=positions,
        velocities=velocities,
        masses=np.full(n, m),
        internal_energy=e,
        smoothing_length=h,
        particle_id=np.arange(n, dtype=np.int64),
    )
