"""Evrard's (1988) collapse: a cold gas sphere of mass M, radius R, rho = M / (2 pi R^2 r), at rest
with e = u0 G M / R (u0 = 0.05), falling in under its own gravity.

Placement: the cell-centred points of a cubic lattice inside the unit sphere, each moved radially
from r0 to r = R r0^(3/2), which maps the uniform M(<r0) ~ r0^3 onto Evrard's M(<r) = M r^2 / R^2
(Evrard 1988; the "stretched lattice" of SWIFT's EvrardCollapse_3D and of Price 2012). All
particles have mass M / N. h starts at eta (m / rho(r))^(1/3).
"""

from __future__ import annotations

import numpy as np

from warpsph.config.params import EvrardSphereParams
from warpsph.model.state import InitialParticles

from .lattice import cubic_lattice
from .smoothing import initial_smoothing_length


def evrard_sphere(init: EvrardSphereParams, G: float, eta: float) -> InitialParticles:
    M, R = init.mass, init.radius
    # lattice in the unit ball with ~N points, N = (pi/6) n_side^3; n_side even, so that no
    # point sits at the centre (where rho ~ 1/r is infinite and h would be 0)
    n_side = max(4, 2 * int(round(0.5 * (6.0 * init.particles / np.pi) ** (1.0 / 3.0))))
    x = cubic_lattice(n_side, 2.0)
    r0 = np.linalg.norm(x, axis=1)
    x = x[r0 < 1.0]
    r0 = r0[r0 < 1.0]
    x = x * (R * np.sqrt(r0))[:, None]  # r = R r0^(3/2)
    n = len(x)
    m = M / n
    r = R * r0**1.5
    rho = M / (2.0 * np.pi * R**2 * r)
    return InitialParticles(
        positions=x,
        velocities=np.zeros((n, 3)),
        masses=np.full(n, m),
        internal_energy=np.full(n, init.thermal_energy * G * M / R),
        smoothing_length=initial_smoothing_length(eta, m, rho),
        particle_id=np.arange(n, dtype=np.int64),
    )
