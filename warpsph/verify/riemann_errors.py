"""Comparison of a Riemann-tube run (1-D, or the periodic 3-D box) with the exact solution (scene
section ``verification``): particle means over the x window, so a 3-D box is scored by x alone."""

from __future__ import annotations

from warpsph.config.params import Params
from warpsph.verify.exact.riemann import GasState, RiemannSolution, l1_errors


def exact_solution(params: Params) -> RiemannSolution | None:
    """The exact solution of a scene's Riemann problem (None for scenes that are none)."""
    init = params.initial
    if init.kind not in ("riemann_tube", "sod_box"):
        return None
    left = GasState(init.left.density, init.left.velocity, init.left.pressure)
    right = GasState(init.right.density, init.right.velocity, init.right.pressure)
    return RiemannSolution(left, right, params.gas.gamma, x0=init.interface)


def riemann_errors(params: Params, final: dict, t: float) -> dict:
    """Particle-mean L1 errors of rho, v, p, e over the scene's verification window at time t."""
    solution = exact_solution(params)
    window = tuple(params.verification.window)
    x = final["positions"][:, 0]
    return l1_errors(
        x,
        final["density"],
        final["velocities"][:, 0],
        final["pressure"],
        final["internal_energy"],
        solution,
        t,
        window=window,
    )
