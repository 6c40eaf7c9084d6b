"""A Riemann problem in a periodic 3-D box: the tube x_range with its mirror image along x (as the
1-D ``boundary: periodic`` tube, initial/tube.py), periodic in y and z with side ``cross_section``.

The box is [x_lo, x_lo + P) x [0, L)^2 with P = 2 (x_hi - x_lo): the left state fills
[2 x_hi - x0 - P, x0) (across the wrap), the right state [x0, 2 x_hi - x0); two interfaces, no
ends. Each state sits on its own cell-centred cubic lattice, spacing d_L and d_R with equal
particle masses m = rho_L d_L^3 = rho_R d_R^3, so d_L / d_R = (rho_R / rho_L)^(1/3). Both lattices
must tile the box exactly: L is a whole number of either spacing, and so are the lengths of the
two regions along x. For Sod's (1978) states (density ratio 8, spacings 1 : 2) and a cross
section that is a whole number of right-hand spacings that holds by construction; other ratios
are refused with a message naming what does not fit.

Each particle is then displaced by a uniform random offset of up to ``jitter`` x its lattice
spacing along each axis (seeded). On the perfect lattice, whose planes face the flow, the
rarefaction stalls: measured at 5625 and 19 440 particles alike, the left star pressure comes
out 29 % above p* and u* 9 % below (a lattice artefact, not resolution: it does not shrink with
N); a jitter of 0.15 spacings gives p* and u* within 2-3 % at 5625 particles.
"""

from __future__ import annotations

import math

import numpy as np

from warpsph.config.params import SodBoxParams
from warpsph.model.state import InitialParticles

from ..errors import SceneError
from .smoothing import initial_smoothing_length


def _count(length: float, spacing: float, what: str) -> int:
    n = length / spacing
    if abs(n - round(n)) > 1e-6 * max(1.0, n):
        raise SceneError(
            f"initial.{what}: {length:g} is not a whole number of lattice spacings ({spacing:.6g}); "
            "equal masses need both lattices to tile the box (use a density ratio that is a whole cube, e.g. 8)"
        )
    return int(round(n))


def sod_box_layout(init: SodBoxParams) -> dict:
    """Spacings and counts of both lattices (SceneError if they cannot tile the box)."""
    lo, hi = init.x_range
    x0 = init.interface
    L = init.cross_section
    rho_l, rho_r = init.left.density, init.right.density
    len_left, len_right = 2.0 * (x0 - lo), 2.0 * (hi - x0)  # with the mirror image
    ratio = (rho_l / rho_r) ** (1.0 / 3.0)  # d_R / d_L
    # N = L^2 (len_left / d_L^3 + len_right / d_R^3) with d_L = d_R / ratio
    d_right = (L * L * (len_left * ratio**3 + len_right) / init.particles) ** (1.0 / 3.0)
    across_right = max(1, int(round(L / d_right)))
    d_right = L / across_right
    d_left = d_right / ratio
    across_left = _count(L, d_left, "cross_section")
    return {
        "d_left": d_left,
        "d_right": d_right,
        "across_left": across_left,
        "across_right": across_right,
        "along_left": _count(len_left, d_left, "x_range"),
        "along_right": _count(len_right, d_right, "x_range"),
        "period": (2.0 * (hi - lo), L, L),
        "box_lo": (lo, 0.0, 0.0),
    }


def _lattice(x_start: float, n_x: int, n_yz: int, spacing: float) -> np.ndarray:
    axis_x = x_start + spacing * (np.arange(n_x) + 0.5)
    axis_yz = spacing * (np.arange(n_yz) + 0.5)
    x, y, z = np.meshgrid(axis_x, axis_yz, axis_yz, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def sod_box(init: SodBoxParams, gamma: float, eta: float) -> tuple[InitialParticles, tuple]:
    """The particles and the periodic box ((x_lo, 0, 0), (P, L, L))."""
    lay = sod_box_layout(init)
    lo, hi = init.x_range
    x0 = init.interface
    P = lay["period"][0]
    left = _lattice(2.0 * hi - x0 - P, lay["along_left"], lay["across_left"], lay["d_left"])
    right = _lattice(x0, lay["along_right"], lay["across_right"], lay["d_right"])
    positions = np.concatenate([left, right])
    is_left = np.arange(len(positions)) < len(left)
    n = len(positions)
    spacing = np.where(is_left, lay["d_left"], lay["d_right"])
    rng = np.random.default_rng(init.seed)
    positions += init.jitter * rng.uniform(-1.0, 1.0, (n, 3)) * spacing[:, None]
    box_lo, period = np.array(lay["box_lo"]), np.array(lay["period"])
    positions = box_lo + np.mod(positions - box_lo, period)  # into the box [x_lo, x_lo + P) x [0, L)^2
    # velocities: +u in the tube, -u in its mirror image (x beyond x_hi)
    sign = np.where(positions[:, 0] > hi, -1.0, 1.0)
    velocities = np.zeros((n, 3))
    velocities[:, 0] = sign * np.where(is_left, init.left.velocity, init.right.velocity)
    rho = np.where(is_left, init.left.density, init.right.density)
    p = np.where(is_left, init.left.pressure, init.right.pressure)
    m = init.left.density * lay["d_left"] ** 3
    if not math.isclose(m, init.right.density * lay["d_right"] ** 3, rel_tol=1e-9):
        raise AssertionError("unequal lattice masses")
    h = initial_smoothing_length(eta, spacing=np.where(is_left, lay["d_left"], lay["d_right"]))
    if 2.0 * h.max() >= 0.5 * min(lay["period"]):
        raise SceneError(
            f"initial.particles: the support 2h = {2.0 * h.max():.3g} must be below half the cross section "
            f"({0.5 * init.cross_section:g}); use more particles or a wider cross_section"
        )
    particles = InitialParticles(
        positions=positions,
        velocities=velocities,
        masses=np.full(n, m),
        internal_energy=p / ((gamma - 1.0) * rho),
        smoothing_length=h,
        particle_id=np.arange(n, dtype=np.int64),
    )
    return particles, (lay["box_lo"], lay["period"])
