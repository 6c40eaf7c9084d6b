"""Sedov-Taylor point explosion: a uniform cube of cold gas with an energy E at its centre.

Particles sit on a cubic lattice (per side the cube root of ``particles``), all of mass
rho0 V / N, at rest. The ambient gas has the pressure ``ambient_pressure`` (near zero: the exact
solution, exact/sedov.py, assumes none). E is deposited kernel-weighted into the particles around
the centre, as SWIFT's SedovBlast_3D and Springel (2005) do: particle i gets the specific energy
E W(r_i, h0) / (m_i sum_j W(r_j, h0)) on top of the ambient one, with h0 = eta x spacing, the
smoothing length the adaptive scheme starts from, so sum_i m_i e_i = E + the ambient energy.
"""

from __future__ import annotations

import numpy as np

from warpsph.config.params import SedovBlastParams
from warpsph.model.state import InitialParticles

from .lattice import cubic_lattice, per_side
from .smoothing import initial_smoothing_length


def cubic_spline_3d(r: np.ndarray, h: float) -> np.ndarray:
    """W(r, h) of the M4 cubic spline in 3-D (eq. 1, sigma = 1/pi, support 2h)."""
    q = r / h
    w = np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0))
    return w / (np.pi * h**3)


def sedov_blast(init: SedovBlastParams, gamma: float, eta: float) -> InitialParticles:
    n_side = per_side(init.particles)
    side = init.box_size
    x = cubic_lattice(n_side, side)
    n = len(x)
    spacing = side / n_side
    m = init.density * side**3 / n
    e = np.full(n, init.ambient_pressure / ((gamma - 1.0) * init.density))
    h0 = initial_smoothing_length(eta, spacing=spacing)
    weights = cubic_spline_3d(np.linalg.norm(x, axis=1), h0)
    e += init.energy * weights / (m * weights.sum())
    return InitialParticles(
        positions=x,
        velocities=np.zeros((n, 3)),
        masses=np.full(n, m),
        internal_energy=e,
        smoothing_length=np.full(n, h0),
        particle_id=np.arange(n, dtype=np.int64),
    )
