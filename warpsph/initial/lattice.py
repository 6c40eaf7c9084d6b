"""Cubic lattices: the particle placement of the 3-D verification scenes."""

from __future__ import annotations

import numpy as np


def cubic_lattice(per_side: int, side: float) -> np.ndarray:
    """per_side^3 cell-centred points of a cube [-side/2, side/2)^3, shape (per_side^3, 3)."""
    spacing = side / per_side
    axis = -0.5 * side + spacing * (np.arange(per_side) + 0.5)
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def per_side(particles: int) -> int:
    """The lattice side count whose cube is nearest to ``particles``."""
    return max(2, int(round(particles ** (1.0 / 3.0))))
