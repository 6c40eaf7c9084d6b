"""Conservation: momentum to round-off (antisymmetric pair forces), energy to the integrator's
order on a smooth problem (the scheme conserves total energy exactly in continuous time, so
the only energy error is the time discretisation's)."""

import math

import numpy as np
import pytest
import warp as wp
from conftest import SCENES

import warpsph
from warpsph.run import Simulation
from warpsph.verify.diagnostics import conserved


def smooth_wave(method, dt, t_end=0.05):
    """Uniform gas (rho = p = 1) with a sinusoidal velocity of amplitude 0.05 c; free ends.
    Returns the relative change of total energy after t_end with a fixed dt."""
    scene = warpsph.load_scene(
        SCENES / "sod.yaml",
        {
            "initial.particles": 200,
            "initial.right": {"density": 1.0, "pressure": 1.0},
            "hydro.smoothing.length": 0.012,  # 2 spacings
            "integrator.method": method,
            "integrator.dt": dt,
            "time.t_end": t_end,
            "time.output_interval": t_end,
        },
    )
    sim = Simulation(scene)
    Y = sim.state.Y.numpy()
    c = math.sqrt(1.4)
    Y[:, 3] = 0.05 * c * np.sin(2 * np.pi * Y[:, 0] / 0.6)
    sim.state.Y.assign(Y)
    integ = sim.integrator
    integ.start()
    e0 = conserved(sim.host_particles())["total_energy"]
    steps = int(round(t_end / dt))
    for _ in range(steps):
        integ.step(dt)
    wp.synchronize()
    return (conserved(sim.host_particles())["total_energy"] - e0) / e0


@pytest.mark.parametrize("method, low, high", [("leapfrog", 2, 2), ("rk4", 4, 5)])
def test_energy_error_converges_at_integrator_order(method, low, high):
    """Halving dt divides the energy error by 2^q with q the observed order. A p-th order method
    has a global error O(dt^p), so q >= p; for a nearly linear oscillation RK4's energy error is
    one order higher (|R(i w dt)|^2 = 1 - (w dt)^6/72 + ..., a dt^5 global drift), so for RK4
    4 <= q <= 5. A half-order margin each side covers the not-yet-asymptotic terms."""
    dt = 1e-3  # the Courant limit is ~1.6e-3 here
    err1 = smooth_wave(method, dt)
    err2 = smooth_wave(method, dt / 2)
    q = math.log2(abs(err1 / err2))
    assert low - 0.5 < q < high + 0.5, (err1, err2, q)
    assert abs(err1) < 1e-5  # and the error is small in absolute terms at this dt


def test_momentum_conserved_to_round_off_through_shocks():
    """Lab tube with shocks, RK45: every pair force is antisymmetric, so sum m v stays at its
    initial value 0 up to round-off: |P| <= 1e-14 * sum m |v| (float64, a few hundred terms
    per sum, ~100 evaluations)."""
    scene = warpsph.load_scene(SCENES / "sod.yaml", {"time.t_end": 0.1, "time.output_interval": 0.1})
    result = warpsph.run(scene)
    m = result.final["masses"]
    v = result.final["velocities"]
    momentum = np.sum(m[:, None] * v, axis=0)
    scale = np.sum(m * np.linalg.norm(v, axis=1))
    assert scale > 0.1  # the gas really moves
    assert np.all(np.abs(momentum) <= 1e-14 * scale)
