"""The smoothing length an adaptive scheme starts from: h = eta (m / rho)^(1/d).

``eta`` (hydro.smoothing.eta) sets the neighbour count; (m / rho)^(1/d) is the mean particle
spacing, which on a lattice is the lattice spacing itself (passed as ``spacing``, so that h is
eta times the spacing exactly as the lattice was laid out). The density loop refines h from here.
"""

from __future__ import annotations

import numpy as np


def initial_smoothing_length(eta: float, masses=None, density=None, *, spacing=None, dimension: int = 3):
    """eta (m / rho)^(1/dimension), or eta x ``spacing`` where the spacing is known."""
    if spacing is None:
        spacing = (np.asarray(masses) / density) ** (1.0 / dimension)
    return eta * spacing
