"""The 3-D verification references against their own known answers: the Sedov-Taylor solution
(warpsph.verify.exact.sedov) against the published xi0, the jump conditions and mass conservation; the
1-D spherical Lagrangian solver (warpsph.verify.exact.spherical_lagrangian) against the pressureless
free fall, the Sedov solution (shock, jump, energy split), its energy conservation and its
first-order convergence with the number of shells on Evrard's collapse."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from warpsph.verify.exact.sedov import SedovSolution
from warpsph.verify.exact.spherical_lagrangian import evrard_sphere, uniform_sphere
from warpsph.verify.spherical_errors import exact_kinetic_energy


def _rounding(tabulated: str) -> float:
    """Half a unit in the last printed decimal of a published value."""
    return 0.5 * 10.0 ** -len(tabulated.partition(".")[2])


def test_sedov_energy_constant_matches_published():
    """The energy integral alpha = E t^2 / (rho0 R_s^5) and xi0 = alpha^(-1/5): Kamm & Timmes
    (2007) give alpha = 0.851072 for gamma 1.4 (their standard spherical case), and xi0 = 1.15167
    is the published value for gamma 5/3; both to their printed precision. The often-quoted
    xi0 = 1.03275 for gamma 1.4 is 2.7e-5 below 0.851072^(-1/5) = 1.032777: it is held to 3e-5."""
    air, monatomic = SedovSolution(1.4), SedovSolution(5.0 / 3.0)
    assert air.alpha == pytest.approx(0.851072, abs=_rounding("0.851072"))
    assert monatomic.xi0 == pytest.approx(1.15167, abs=_rounding("1.15167"))
    assert air.xi0 == pytest.approx(1.03275, rel=3e-5)


@pytest.mark.parametrize("gamma", [1.1, 5.0 / 3.0, 3.0])
def test_sedov_profiles_meet_the_jump_conditions_and_conserve_mass(gamma):
    """Just inside the shock the profiles take the strong-shock Rankine-Hugoniot values
    rho0 (g+1)/(g-1), 2U/(g+1), 2 rho0 U^2/(g+1) (U = 0.4 R_s/t; to 1e-6: the profiles are smooth
    there, and lambda = 1 - 1e-9 is 1e-9 away); the swept-up mass int rho 4 pi r^2 dr over the
    shocked sphere equals rho0 4/3 pi R_s^3 and the energy int (rho v^2/2 + p/(g-1)) dV equals E,
    both to 1e-4 (the trapezoid rule on 10 000 radii clustered at the shock; both integrals are independent of how xi0
    was computed, the energy one goes through the profile inversion, not the V quadrature)."""
    energy, rho0, t = 2.0, 1.5, 0.3
    sol = SedovSolution(gamma, energy, rho0)
    R = sol.shock_radius(t)
    U = 0.4 * R / t
    at_shock = sol.profiles(np.array([R * (1.0 - 1e-9)]), t)
    assert at_shock["density"][0] == pytest.approx(rho0 * (gamma + 1.0) / (gamma - 1.0), rel=1e-6)
    assert at_shock["velocity"][0] == pytest.approx(2.0 * U / (gamma + 1.0), rel=1e-6)
    assert at_shock["pressure"][0] == pytest.approx(2.0 * rho0 * U * U / (gamma + 1.0), rel=1e-6)
    outside = sol.profiles(np.array([1.01 * R]), t)
    assert (outside["density"][0], outside["velocity"][0], outside["pressure"][0]) == (rho0, 0.0, 0.0)
    # cluster radii towards the shock, where the profiles are steep
    r = R * (1.0 - (1.0 - np.linspace(0.0, 1.0, 10001)) ** 2)[1:-1]
    prof = sol.profiles(r, t)
    shell = 4.0 * math.pi * r * r
    mass = np.trapezoid(prof["density"] * shell, r)
    total = np.trapezoid((0.5 * prof["density"] * prof["velocity"] ** 2 + prof["pressure"] / (gamma - 1.0)) * shell, r)
    assert mass == pytest.approx(rho0 * 4.0 / 3.0 * math.pi * R**3, rel=1e-4)
    assert total == pytest.approx(energy, rel=1e-4)


def test_sedov_rejects_singular_gamma():
    with pytest.raises(ValueError, match="gamma"):
        SedovSolution(2.0)


def _cycloid_radius(t: float, t_ff: float) -> float:
    """r / r0 of a shell of a pressureless uniform sphere: r = r0 cos^2 b,
    t = (b + sin b cos b) sqrt(r0^3 / (2 G M)), which reaches 0 at t_ff = (pi/2) sqrt(R^3/(2GM))."""
    tau = t_ff / (0.5 * math.pi)
    b = brentq(lambda b: (b + math.sin(b) * math.cos(b)) * tau - t, 0.0, 0.5 * math.pi)
    return math.cos(b) ** 2


def test_lagrangian_free_fall_converges_to_the_cycloid_at_second_order():
    """A cold uniform sphere (M = R = G = 1, no pressure, no viscosity) falls homologously: every
    node follows the cycloid and all reach the centre at t_ff = (pi/2) sqrt(R^3/(2GM)). The
    node radii at 0.5 and 0.9 t_ff are within 1e-4 of it, and halving the free-fall step factor
    cuts the error by 4 (3 allowed): the kick-drift-kick integrator's second order."""
    t_ff = 0.5 * math.pi * math.sqrt(1.0 / 2.0)
    errors = []
    for factor in (0.02, 0.01):
        sphere = uniform_sphere(
            50, 1.0, density=3.0 / (4.0 * math.pi), G=1.0, free_fall=factor, c_quadratic=0.0, c_linear=0.0
        )
        r0 = sphere.radii.copy()
        worst = 0.0
        for fraction in (0.5, 0.9):
            sphere.run(fraction * t_ff)
            worst = max(
                worst, float(np.max(np.abs(sphere.radii[1:] / r0[1:] / _cycloid_radius(fraction * t_ff, t_ff) - 1.0)))
            )
        errors.append(worst)
    assert errors[0] < 1e-4
    assert errors[0] / errors[1] > 3.0


def test_lagrangian_sedov_blast_matches_the_exact_solution():
    """E = 1 in the innermost 1 % of 300 equal-width shells of cold gas (rho 1, gamma 5/3), run
    until R_s = 0.8: the densest shell sits within 3 shell widths (0.75 %) of the exact shock
    radius, its density within 5 % of the jump 4 rho0 (the viscosity spreads the jump over ~3
    shells); the kinetic energy is within 2 % of the exact solution's (28.3 % of E; measured
    +0.5 %, the first-order smearing of the shell), an independent check of the split the SPH
    blast is compared with; and the total stays E to 1e-9 (measured 2e-13: the compatible update
    conserves energy to its fixed-point tolerance)."""
    shells = 300
    cold = uniform_sphere(shells, 1.0, density=1.0)
    energy = np.zeros(shells)
    energy[: shells // 100] = 1.0 / cold.shell_masses[: shells // 100].sum()
    blast = uniform_sphere(shells, 1.0, density=1.0, energy=energy)
    sol = SedovSolution(5.0 / 3.0)
    t = (0.8 / sol.xi0) ** 2.5
    blast.run(t)
    prof = blast.profiles()
    k = int(np.argmax(prof["density"]))
    assert abs(prof["radius"][k] - sol.shock_radius(t)) < 3.0 / shells
    assert prof["density"][k] == pytest.approx(4.0, rel=0.05)
    energies = blast.energies()
    assert energies["kinetic"] == pytest.approx(exact_kinetic_energy(sol, t)[0], rel=0.02)
    assert energies["total"] == pytest.approx(1.0, abs=1e-9)


def test_lagrangian_evrard_conserves_energy_at_second_order():
    """Evrard's sphere on 60 shells to t = 3 (collapse, bounce, outgoing shock): the total energy
    stays within 1e-4 of |E_pot(0)| = 2/3 (measured 3.3e-5), and halving the Courant factor cuts
    the drift by more than 2.5 (measured 3.0): the hydrodynamics conserves energy exactly, what
    is left is the leapfrog's second-order error in the gravitational energy (a factor 4 where
    every step halves; the free-fall limit, which does not, sets some of them)."""
    drifts = []
    for courant in (0.25, 0.125):
        sphere = evrard_sphere(60, courant=courant).run(3.0, record_every=0.25)
        totals = np.array([row["total"] for row in sphere.history])
        drifts.append(float(np.max(np.abs(totals - totals[0]))) / (2.0 / 3.0))
    assert drifts[0] < 1e-4
    assert drifts[0] / drifts[1] > 2.5


def test_lagrangian_evrard_converges_at_first_order_in_the_shells():
    """Evrard's energies at t = 1.2 (just after the bounce, shocks everywhere in the core) on
    60, 120 and 240 shells: the change from 120 to 240 is at most 0.6 of that from 60 to 120
    (first order: 0.5; measured 0.52 for E_th and 0.53 for E_pot). The shocks are captured at
    first order, so the error of the reference falls as 1/N (docs/verification-3d.md: the
    ladder to 8000 shells)."""
    values = {name: [] for name in ("thermal", "potential")}
    for shells in (60, 120, 240):
        energies = evrard_sphere(shells).run(1.2).energies()
        for name in values:
            values[name].append(energies[name])
    for name, (coarse, middle, fine) in values.items():
        assert abs(fine - middle) < 0.6 * abs(middle - coarse), name
