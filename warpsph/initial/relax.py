"""Relaxation of one planet before a run: damped, isentropic evolution to the SPH equilibrium.

A polytrope sampled by particles (or a lab planet file) is in hydrostatic equilibrium only in the
continuum: the SPH density and pressure gradient of the particle set differ from the profile, so
the planet would ring (and the lab's planet expands). Relaxation evolves the planet alone with the
run's own force model (hydro + self-gravity, same smoothing, same precision and device) and

  * damps the velocities, v <- v exp(-dt / t_damp), t_damp = relax.damping_time t_dyn;
  * keeps each particle on its adiabat: after every step e_i = A_i rho_i^(Gamma-1) / (gamma-1),
    with A_i the particle's polytropic constant (p = A rho^Gamma; Gamma = 1 + 1/n for a polytrope,
    Gamma = gamma with A_i = p_i / rho_i^gamma for a lab file). Shock heating while the particle
    set settles is therefore discarded instead of puffing the planet up.

for ``relax.dynamical_times`` t_dyn = sqrt(R^3 / (G M)), or, given a stop rule
(:class:`warpsph.initial.relax_criterion.SettleCriterion`, asked after every whole t_dyn), until it says
the planet has settled or its cap is reached. At the end the velocities are set to
zero, the body is recentred on its centre of mass, the density is evaluated once more and
e_i = A_i rho_i^(Gamma-1) / (gamma-1) is set from it, so the run starts from a consistent state.

Time steps are leapfrog steps with the scene's Courant and force factors, taken by the run's own
time loop (:class:`warpsph.integrate.stepper.Stepper`): the damping and the adiabat are its per-step hook
(one extra launch after each step), the neighbour grid is refitted every 0.1 t_dyn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import warp as wp

from warpsph.config.params import Params
from warpsph.config.preflight import check_steps
from warpsph.integrate.integrators import Leapfrog
from warpsph.integrate.stepper import RefitEvery, Stepper
from warpsph.kernels import instantiate
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState


@wp.kernel
def damp_and_set_adiabat(
    Y: wp.array2d(dtype=Any),
    density: wp.array(dtype=Any),
    entropy: wp.array(dtype=Any),
    gamma_poly_minus_1: Any,
    inv_gamma_minus_1: Any,
    factor: Any,
):
    """v_i *= factor; e_i = A_i rho_i^(Gamma - 1) / (gamma - 1)."""
    i = wp.tid()
    Y[i, 3] = Y[i, 3] * factor
    Y[i, 4] = Y[i, 4] * factor
    Y[i, 5] = Y[i, 5] * factor
    Y[i, 6] = entropy[i] * wp.pow(density[i], gamma_poly_minus_1) * inv_gamma_minus_1


instantiate(globals())  # float32 and float64 overloads: the module compiles once


@dataclass
class RelaxReport:
    """What a relaxation did: steps, length in t_dyn, and the remaining motion."""

    steps: int
    dynamical_times: float
    rms_speed_before_reset: float  # internal units, just before the velocities are zeroed
    r50: float
    r90: float
    density: np.ndarray  # final SPH density (internal units)
    pressure: np.ndarray  # final pressure (internal units)
    verdict: object = None  # the stop rule's last Verdict (None for a fixed length)


def _mass_radii(positions: np.ndarray, masses: np.ndarray) -> tuple[float, float]:
    com = np.sum(masses[:, None] * positions, axis=0) / np.sum(masses)
    r = np.linalg.norm(positions - com, axis=1)
    order = np.argsort(r)
    cum = np.cumsum(masses[order]) / np.sum(masses)
    return float(r[order][np.searchsorted(cum, 0.5)]), float(r[order][np.searchsorted(cum, 0.9)])


def relax_body(
    params: Params,
    particles: InitialParticles,
    entropy: np.ndarray,
    gamma_poly: float,
    t_dyn: float,
    dynamical_times: float,
    damping_time: float,
    device: str,
    criterion=None,
    length_unit: float = 1.0,
) -> tuple[InitialParticles, RelaxReport]:
    """Relax one body (internal units, G = 1) and return it at rest with a consistent energy.

    ``params``: the run's parameters (the relaxation uses its gas, hydro, integrator and gravity).

    ``entropy`` holds A_i (internal units), ``gamma_poly`` the exponent Gamma of p = A rho^Gamma,
    ``t_dyn`` the body's dynamical time (internal units); ``damping_time`` is in t_dyn.
    ``criterion``: a SettleCriterion; then ``dynamical_times`` is ignored and the relaxation runs
    until its verdict stops it (the verdict is in the report). ``length_unit``: the body's unit of
    length in scene units (its radius), for the scene's lengths (gravity.softening).
    """
    gamma = params.gas.gamma
    state = ParticleState(particles, 3, params.scene.precision, device)
    # the body relaxes alone: an external point mass acts from the run's start (and the relaxed
    # planet's cache key does not depend on it)
    model = ForceModel(replace(params, point_mass=None), state, internal={"G": 1.0, "length": length_unit})
    s = state.scalar
    A = state.array(entropy)
    args_const = (s(gamma_poly - 1.0), s(1.0 / (gamma - 1.0)))

    def set_adiabat(factor: float) -> None:
        wp.launch(
            damp_and_set_adiabat,
            dim=state.count,
            inputs=[state.Y, state.density, A, *args_const, s(factor)],
            device=device,
        )

    # density of the initial positions (e does not enter it), then the energy of the adiabat
    model.rhs(state.Y, state.F)
    set_adiabat(1.0)
    integ = Leapfrog(model, params.integrator)
    integ.start()
    t_end = (criterion.max_dynamical_times if criterion is not None else dynamical_times) * t_dyn
    t_damp = damping_time * t_dyn
    max_steps = params.integrator.max_steps
    check_steps("relaxation (initial.relax.dynamical_times)", t_end, integ.dt_next, max_steps)
    # with a stop rule, the loop lands on every whole t_dyn and asks the rule there
    if criterion is not None:
        targets = [k * t_dyn for k in range(1, int(math.ceil(t_end / t_dyn - 1e-9)) + 1)]
        targets[-1] = t_end
    else:
        targets = [t_end] if t_end > 0.0 else []
    verdict = None

    def ask_criterion(t: float) -> None:
        nonlocal verdict
        now = state.host()
        kinetic = 0.5 * float(np.sum(now["masses"] * np.sum(now["velocities"] ** 2, axis=1)))
        verdict = criterion.update(round(t / t_dyn, 9), kinetic, _mass_radii(now["positions"], now["masses"])[1])

    stepper = Stepper(
        integ,
        targets,
        max_steps=max_steps,
        on_step=lambda t, dt: set_adiabat(math.exp(-dt / t_damp)),
        on_output=ask_criterion if criterion is not None else None,
        refit=RefitEvery(0.1 * t_dyn),
        should_stop=(lambda: verdict.reason if verdict is not None and verdict.stop else None)
        if criterion is not None
        else None,
        label="relaxation step",
    )
    stepper.run()
    t, steps = stepper.t, stepper.step
    host = state.host()
    v = host["velocities"]
    m = host["masses"]
    rms = float(np.sqrt(np.sum(m * np.sum(v * v, axis=1)) / np.sum(m)))
    # at rest, centred, with the energy of the adiabat at the final SPH density
    x = host["positions"]
    x = x - np.sum(m[:, None] * x, axis=0) / np.sum(m)
    rows = state.Y.numpy()
    rows[:, 0:3] = x
    rows[:, 3:6] = 0.0
    state.Y.assign(rows)
    model.refit_grid()
    model.rhs(state.Y, state.F)
    set_adiabat(1.0)
    wp.synchronize_device(device)
    host = state.host()
    r50, r90 = _mass_radii(host["positions"], host["masses"])
    relaxed = replace(
        particles,
        positions=host["positions"],
        velocities=np.zeros_like(host["positions"]),
        internal_energy=host["internal_energy"],
        smoothing_length=host["smoothing_length"],
    )
    return relaxed, RelaxReport(
        steps, t / t_dyn if t_dyn > 0 else 0.0, rms, r50, r90, host["density"], host["pressure"], verdict
    )
