"""An external point mass: the softened potential of a mass M fixed at r0 (scene section ``point_mass``).

    a_i   = -G M (r_i - r0) / (|r_i - r0|^2 + eps^2)^(3/2)                              (17)
    phi_i = -G M / (|r_i - r0|^2 + eps^2)^(1/2),   E_ext = sum_i m_i phi_i              (18)

(docs/physics.md). eps is a Plummer softening, the form of SWIFT's ``point_mass_softened``
potential; eps = 0 is SWIFT's ``point_mass`` (Newtonian). With eps = 0 a particle at r0 has no
finite force: the run then stops with a non-finite state (exit 3), so an orbit that can reach the
centre needs eps > 0. The force is minus the gradient of phi, so kinetic + thermal + E_ext (+ the
self-gravity energy) is the run's conserved total.

Imported only by scenes with a ``point_mass`` section (its registry entry is lazy). The term is
row-local: each particle's acceleration depends on its own position only, so it is one
row-launch per evaluation (joining the step's captured graph), for the active particles only:
with individual time steps an inactive particle keeps F of its last evaluation, to which the
external acceleration was added then.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import warp as wp

from ..kernels import PRECISIONS
from .base import Term

wp.set_module_options({"enable_backward": False})


@wp.kernel
def point_mass_acceleration(
    points: wp.array(dtype=Any),
    active: wp.array(dtype=Any),
    centre: Any,
    gm: Any,
    softening2: Any,
    F: wp.array2d(dtype=Any),
    potential: wp.array(dtype=Any),
):
    """F[i, 3:6] += a_i of (17), potential_i = phi_i of (18), for the active particles."""
    i = wp.tid()
    if active[i] == type(gm)(0.0):
        return
    d = points[i] - centre
    inv_r = type(gm)(1.0) / wp.sqrt(wp.dot(d, d) + softening2)
    g = gm * inv_r * inv_r * inv_r
    F[i, 3] = F[i, 3] - g * d[0]
    F[i, 4] = F[i, 4] - g * d[1]
    F[i, 5] = F[i, 5] - g * d[2]
    potential[i] = -gm * inv_r


# both precisions in the one module of this file (compiled together, cached once)
for _scalar, _vector in PRECISIONS:
    wp.overload(
        point_mass_acceleration,
        {
            "points": wp.array(dtype=_vector),
            "active": wp.array(dtype=_scalar),
            "centre": _vector,
            "gm": _scalar,
            "softening2": _scalar,
            "F": wp.array2d(dtype=_scalar),
            "potential": wp.array(dtype=_scalar),
        },
    )


class PointMass(Term):
    """Adds (17) to every particle's acceleration rows of F; energy() is (18)."""

    name = "point_mass"

    @classmethod
    def wanted(cls, params, scheme) -> bool:
        return params.point_mass is not None

    def __init__(self, setup):
        """The scene's mass, position and softening (scene units) in the run's internal units:
        G M in L^3 / T^2, r0 and eps in L (setup.units)."""
        cfg, units, st = setup.params.point_mass, setup.units, setup.state
        self.state = st
        self.launcher = setup.launcher
        s = st.scalar
        self.gm = s(cfg.G * cfg.mass * units.time**2 / units.length**3)
        self.centre = st.vector(*(x / units.length for x in cfg.position))
        self.softening2 = s((cfg.softening / units.length) ** 2)
        self.potential = st.zeros()

    def accumulate(self, F):
        st = self.state
        self.launcher.row_launch(
            point_mass_acceleration,
            inputs=[st.points, st.active, self.centre, self.gm, self.softening2],
            outputs=[F, self.potential],
        )

    def energy(self) -> float:
        """E_ext = sum_i m_i phi_i at the last evaluated positions (host copy)."""
        return float(np.sum(self.state.mass.numpy().astype(np.float64) * self.potential.numpy()))
