"""Comparison of a Riemann-tube run (1-D, or the periodic 3-D box) with the exact solution (scene
section ``verification``): particle means over the x window, so a 3-D box is scored by x alone."""

from __future__ import annotations

from .exact.riemann import GasState, RiemannSolution, l1_errors


def exact_solution(scene_data: dict) -> RiemannSolution | None:
    """The exact solution of a resolved scene's Riemann problem (None for other scenes)."""
    init = scene_data["initial"]
    if init.get("kind") not in ("riemann_tube", "sod_box"):
        return None
    left = GasState(init["left"]["density"], init["left"]["velocity"], init["left"]["pressure"])
    right = GasState(init["right"]["density"], init["right"]["velocity"], init["right"]["pressure"])
    return RiemannSolution(left, right, scene_data["gas"]["gamma"], x0=init["interface"])


def riemann_errors(scene, final: dict, t: float) -> dict:
    """Particle-mean L1 errors of rho, v, p, e over the scene's verification window at time t."""
    solution = exact_solution(scene.data)
    window = tuple(scene["verification"]["window"])
    x = final["positions"][:, 0]
    return l1_errors(x, final["density"], final["velocities"][:, 0], final["pressure"], final["internal_energy"], solution, t, window=window)
