"""Tests for warpsph.initial.polytrope: Lane–Emden solution, polytrope structure, placement.

Reference values: docs/physics.md "Polytropes" (Chandrasekhar 1939) and closed forms for n = 0, 1;
scipy (tests only) gives an independent high-accuracy integration of the Lane–Emden equation.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, quad, solve_ivp, trapezoid
from scipy.spatial import cKDTree

from warpsph.initial.polytrope import Polytrope, build_polytrope, lane_emden, place_particles

G_SI = 6.674e-11
M_PLANET = 1.7507e27  # kg, the lab's planet
R_PLANET = 7.0e7  # m


# --- Lane–Emden -------------------------------------------------------------------------------


def test_n0_matches_closed_form():
    xi, theta, dtheta, xi1 = lane_emden(0.0)
    assert xi1 == pytest.approx(math.sqrt(6.0), rel=1e-12)
    np.testing.assert_allclose(theta, 1.0 - xi**2 / 6.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dtheta, -xi / 3.0, rtol=0, atol=1e-12)
    assert -(xi1**2) * dtheta[-1] == pytest.approx(2.0 * math.sqrt(6.0), rel=1e-12)


def test_n1_matches_closed_form():
    xi, theta, dtheta, xi1 = lane_emden(1.0)
    assert xi1 == pytest.approx(math.pi, rel=1e-12)
    x = xi[1:]
    np.testing.assert_allclose(theta[1:], np.sin(x) / x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dtheta[1:], (x * np.cos(x) - np.sin(x)) / x**2, rtol=0, atol=1e-12)
    assert -(xi1**2) * dtheta[-1] == pytest.approx(math.pi, rel=1e-12)


@pytest.mark.parametrize(
    "n, xi1_ref, omega_ref",
    [
        (1.5, 3.65375, 2.71406),  # docs/physics.md
        (2.5, 5.35528, 2.18720),  # docs/physics.md
        (3.0, 6.89685, 2.01824),  # standard value (Chandrasekhar 1939, ch. IV)
    ],
)
def test_tabulated_values(n, xi1_ref, omega_ref):
    _, _, dtheta, xi1 = lane_emden(n)
    # References are given to 5 decimals: agreement to half a unit in the last place.
    assert abs(xi1 - xi1_ref) < 6e-6
    assert abs(-(xi1**2) * dtheta[-1] - omega_ref) < 6e-6


@pytest.mark.parametrize("n", [0.5, 2.0, 3.5, 4.5])
def test_matches_independent_scipy_integration(n):
    xi, theta, dtheta, xi1 = lane_emden(n)

    def rhs(x, y):
        return [y[1], -(max(y[0], 0.0) ** n) - 2.0 * y[1] / x]

    def surface(x, y):
        return y[0]

    surface.terminal = True
    surface.direction = -1
    x0 = 1e-3
    y0 = [1 - x0**2 / 6 + n * x0**4 / 120, -x0 / 3 + n * x0**3 / 30]
    sol = solve_ivp(rhs, (x0, 100.0), y0, method="DOP853", rtol=1e-12, atol=1e-14, events=surface, dense_output=True)
    xi1_ref = sol.t_events[0][0]
    assert xi1 == pytest.approx(xi1_ref, rel=1e-9)
    sel = slice(100, -1, 997)
    ref = sol.sol(xi[sel])
    np.testing.assert_allclose(theta[sel], ref[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(dtheta[sel], ref[1], rtol=0, atol=1e-9)
    assert dtheta[-1] == pytest.approx(sol.y_events[0][0][1], rel=1e-8)


def test_table_layout():
    xi, theta, dtheta, xi1 = lane_emden(2.5, dxi=1e-3)
    assert xi.shape == theta.shape == dtheta.shape
    assert xi[0] == 0.0 and theta[0] == 1.0 and dtheta[0] == 0.0
    assert xi[-1] == xi1 and theta[-1] == 0.0
    assert np.all(np.diff(xi) > 0) and np.all(np.diff(theta) < 0)
    assert np.all(theta[:-1] > 0)
    np.testing.assert_allclose(np.diff(xi[:-1]), 1e-3, rtol=1e-9)
    with pytest.raises(ValueError):
        theta[3] = 0.5  # read-only: the table is cached and shared
    # Coarser step still gives the surface to RK4 accuracy.
    assert xi1 == pytest.approx(5.355275459, rel=1e-9)


@pytest.mark.parametrize("n", [5.0, 5.5, -0.1, float("nan"), float("inf"), "x"])
def test_rejects_bad_index(n):
    with pytest.raises(ValueError, match="n"):
        lane_emden(n)
    with pytest.raises(ValueError):
        build_polytrope(n, 1.0, 1.0, 1.0)


@pytest.mark.parametrize("dxi", [0.0, -1e-4, 0.5, float("nan")])
def test_rejects_bad_step(dxi):
    with pytest.raises(ValueError, match="dxi"):
        lane_emden(1.5, dxi)


# --- polytrope structure ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "n, mass, radius, G",
    [
        (2.5, M_PLANET, R_PLANET, G_SI),  # SI
        (1.5, 1.0, 1.0, 1.0),  # internal units
        (1.0, 3.0, 0.5, 2.0),
    ],
)
def test_build_reproduces_mass_and_scales(n, mass, radius, G):
    poly = build_polytrope(n, mass, radius, G)
    assert isinstance(poly, Polytrope)
    omega = -(poly.xi1**2) * poly.dtheta[-1]
    assert poly.a == pytest.approx(radius / poly.xi1, rel=1e-14)
    # M = 4π a³ ρ_c (−ξ₁² θ'(ξ₁))
    assert 4 * math.pi * poly.a**3 * poly.rho_c * omega == pytest.approx(mass, rel=1e-12)
    # a² = (n+1) K ρ_c^(1/n − 1) / (4πG)
    a2 = (n + 1) * poly.K * poly.rho_c ** (1 / n - 1) / (4 * math.pi * G)
    assert a2 == pytest.approx(poly.a**2, rel=1e-12)
    assert poly.central_pressure == pytest.approx(poly.K * poly.rho_c ** (1 + 1 / n), rel=1e-12)
    r = np.linspace(0.0, radius * 0.999, 50)
    np.testing.assert_allclose(poly.pressure(r), poly.K * poly.density(r) ** (1 + 1 / n), rtol=1e-9, atol=0)
    assert float(poly.density(0.0)) == pytest.approx(poly.rho_c, rel=1e-14)
    assert float(poly.enclosed_mass(radius)) == pytest.approx(mass, rel=1e-14)
    assert float(poly.enclosed_mass(2 * radius)) == mass
    assert float(poly.density(radius)) == 0.0 and float(poly.pressure(1.5 * radius)) == 0.0
    assert poly.dynamical_time == pytest.approx(math.sqrt(radius**3 / (G * mass)))


def test_central_concentration_n25():
    poly = build_polytrope(2.5, M_PLANET, R_PLANET, G_SI)
    rho_mean = 3 * M_PLANET / (4 * math.pi * R_PLANET**3)
    assert poly.mean_density == pytest.approx(rho_mean)
    assert poly.rho_c / rho_mean == pytest.approx(23.41, abs=0.005)  # docs/physics.md


def test_n0_is_uniform_sphere():
    poly = build_polytrope(0.0, 2.0, 1.5, 1.0)
    rho = 2.0 / (4 / 3 * math.pi * 1.5**3)
    r = np.linspace(0, 1.49, 20)
    np.testing.assert_allclose(poly.density(r), rho, rtol=1e-12)
    np.testing.assert_allclose(poly.enclosed_mass(r), 2.0 * (r / 1.5) ** 3, rtol=1e-10, atol=1e-15)
    # p = (2π/3) G ρ² (R² − r²); K has no meaning for n = 0.
    np.testing.assert_allclose(poly.pressure(r), 2 * math.pi / 3 * rho**2 * (1.5**2 - r**2), rtol=1e-10)
    assert math.isnan(poly.K)


@pytest.mark.parametrize("n", [0.5, 1.5, 2.5, 3.0])
def test_enclosed_mass_is_integral_of_density(n):
    """M(r) from the closed form −ξ²θ' against adaptive quadrature of 4πr²ρ (handles ρ ∝ (R−r)ⁿ)."""
    poly = build_polytrope(n, M_PLANET, R_PLANET, G_SI)
    for frac in (0.05, 0.3, 0.6, 0.9, 0.999, 1.0):
        r = frac * R_PLANET
        m_quad, _ = quad(
            lambda s: 4 * math.pi * s**2 * float(poly.density(s)), 0.0, r, epsabs=0.0, epsrel=1e-12, limit=200
        )
        assert float(poly.enclosed_mass(r)) == pytest.approx(m_quad, rel=1e-9)


@pytest.mark.parametrize("n", [1.0, 1.5, 2.5, 3.0])
def test_hydrostatic_equilibrium(n):
    """dp/dr = −G M(r) ρ / r², with dp/dr by finite differences of the tabulated pressure."""
    poly = build_polytrope(n, M_PLANET, R_PLANET, G_SI)
    r = poly.a * poly.xi[::10]
    p = poly.pressure(r)
    dpdr = np.gradient(p, r, edge_order=2)
    inner = slice(1, -2)
    rhs = -G_SI * poly.enclosed_mass(r[inner]) * poly.density(r[inner]) / r[inner] ** 2
    scale = np.max(np.abs(rhs))
    np.testing.assert_allclose(dpdr[inner], rhs, rtol=0, atol=1e-6 * scale)


@pytest.mark.parametrize("n", [0.0, 1.0, 1.5, 2.5, 3.0, 4.0])
def test_gravitational_energy_matches_quadrature(n):
    """−∫ G M(r)/r dm with M(r) itself from quadrature of 4πr²ρ, against −3/(5−n) G M²/R."""
    poly = build_polytrope(n, M_PLANET, R_PLANET, G_SI)
    r = poly.a * poly.xi
    rho = poly.rho_c * poly.theta**n  # on the tabulation (keeps ρ(R⁻) = ρ_c for n = 0)
    dmdr = 4 * math.pi * r**2 * rho
    m = cumulative_trapezoid(dmdr, r, initial=0.0)
    integrand = np.zeros_like(r)
    integrand[1:] = G_SI * m[1:] / r[1:] * dmdr[1:]
    e_quad = -trapezoid(integrand, r)
    e_ref = -3.0 / (5.0 - n) * G_SI * M_PLANET**2 / R_PLANET
    assert poly.gravitational_energy() == e_ref
    assert e_quad == pytest.approx(e_ref, rel=1e-7)  # trapezoid on the dxi = 1e-4 table: ~1e-9


def test_radius_of_mass_fraction_inverts_enclosed_mass():
    poly = build_polytrope(2.5, M_PLANET, R_PLANET, G_SI)
    q = np.concatenate([[0.0, 1e-9, 1e-6], np.linspace(0.01, 0.99, 99), [1 - 1e-6, 1.0]])
    r = poly.radius_of_mass_fraction(q)
    assert r[0] == 0.0 and r[-1] == pytest.approx(R_PLANET, rel=1e-15)
    assert np.all(np.diff(r) > 0)
    np.testing.assert_allclose(poly.enclosed_mass(r) / M_PLANET, q, rtol=1e-10, atol=1e-15)
    assert float(poly.radius_of_mass_fraction(0.5)) == pytest.approx(r[q == 0.5][0])
    for bad in (-0.1, 1.1, float("nan")):
        with pytest.raises(ValueError):
            poly.radius_of_mass_fraction(bad)
    with pytest.raises(ValueError):
        poly.density(-1.0)


@pytest.mark.parametrize(
    "args",
    [(2.5, 0.0, 1.0, 1.0), (2.5, 1.0, -1.0, 1.0), (2.5, 1.0, 1.0, 0.0), (2.5, float("inf"), 1, 1), (2.5, "big", 1, 1)],
)
def test_build_rejects_bad_parameters(args):
    with pytest.raises(ValueError):
        build_polytrope(*args)


# --- particle placement -----------------------------------------------------------------------


def _enclosed_deviation(poly, pos):
    """max over r of |#{rᵢ <= r}/N − M(r)/M|, evaluated on both sides of every particle's step."""
    r = np.sort(np.linalg.norm(pos, axis=1))
    f = poly.enclosed_mass(r) / poly.mass
    count = r.size
    above = np.arange(1, count + 1) / count  # particle curve just at/after each rᵢ
    below = np.arange(0, count) / count  # ... and just before
    return float(max(np.max(np.abs(f - above)), np.max(np.abs(f - below))))


@pytest.mark.parametrize("n", [0.0, 1.5, 2.5])
@pytest.mark.parametrize("count", [50, 51, 1000, 4001])
def test_placement_matches_enclosed_mass(n, count):
    """Enclosed-mass tolerance, derived from the discretisation.

    Equal masses m = M/N make the particles' enclosed mass a staircase. place_particles puts
    particles in ± pairs at equal radius (for an exactly zero centre of mass), so each step is
    2m and is centred on M(r): the deviation is exactly m/M = 1/N, attained at every pair (the
    best a pair-symmetric set can do; single particles could reach 1/(2N)). For comparison, random
    sampling deviates by ~1/√N (Kolmogorov–Smirnov), and a lattice mapped by (r₀/R₀)³ without
    the count correction by the lattice-sphere noise, ~0.5–1.7/√N for these N.
    """
    poly = build_polytrope(n, M_PLANET, R_PLANET, G_SI)
    pos = place_particles(poly, count, seed=7)
    assert pos.shape == (count, 3) and pos.dtype == np.float64
    r = np.linalg.norm(pos, axis=1)
    assert np.all(r < R_PLANET)
    dev = _enclosed_deviation(poly, pos)
    assert dev <= 1.0 / count + 1e-12
    # Centre of mass: zero to rounding (x → −x symmetric set).
    assert np.linalg.norm(pos.mean(axis=0)) < 1e-12 * R_PLANET
    if count % 2:
        assert np.count_nonzero(r == 0.0) == 1


def test_placement_is_deterministic_per_seed():
    poly = build_polytrope(2.5, 1.0, 1.0, 1.0)
    a = place_particles(poly, 500, seed=3)
    b = place_particles(poly, 500, seed=3)
    c = place_particles(poly, 500, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    # A different seed rotates and shifts the lattice; the radii still fill the same mass bins.
    np.testing.assert_allclose(np.sort(np.linalg.norm(a, axis=1)), np.sort(np.linalg.norm(c, axis=1)), rtol=1e-12)


@pytest.mark.parametrize("count", [1, 2, 3])
def test_placement_tiny_counts(count):
    poly = build_polytrope(1.5, 1.0, 1.0, 1.0)
    pos = place_particles(poly, count)
    assert pos.shape == (count, 3)
    assert np.all(np.linalg.norm(pos, axis=1) < 1.0)
    assert np.allclose(pos.sum(axis=0), 0.0, atol=1e-15)


@pytest.mark.parametrize("count", [0, -5, 2.5, True, "10"])
def test_placement_rejects_bad_count(count):
    poly = build_polytrope(1.5, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="count"):
        place_particles(poly, count)


@pytest.mark.parametrize("count", [20000, 20001])
def test_placement_local_spacing(count):
    """Low noise: neighbour distances are the fcc ones, d = 2^(1/6) (m/ρ)^(1/3) ≈ 1.12 (m/ρ)^(1/3).

    For n = 0 the radial map is the identity up to scale, so the whole ball keeps the lattice;
    for n = 2.5 the core (inner 10 % of the mass, where ρ ≈ ρ̄(<r)) keeps it too. Only two places
    come closer: the plane z = 0 through the centre, where the two x → −x halves meet (a stacking
    fault) and can stack atop at
    √(2/3) d ≈ 0.82 d (less a few % where the mass bins move the innermost pairs), and, for odd
    counts, the centre particle, whose nearest pair fills the mass bin (1/N, 3/N] and so sits at
    (6/(4π))^(1/3) (m/ρ)^(1/3) ≈ 0.70 d. Further out in n = 2.5 the map stretches radially and
    compresses tangentially; that is only tested against a floor.
    """
    d_fcc = 2 ** (1 / 6)
    lo = 0.75 if count % 2 == 0 else 0.65
    for n, q_max in ((0.0, 1.0), (2.5, 0.1)):
        poly = build_polytrope(n, 1.0, 1.0, 1.0)
        pos = place_particles(poly, count, seed=1)
        r = np.linalg.norm(pos, axis=1)
        dist, _ = cKDTree(pos).query(pos, k=2)
        ratio = dist[:, 1] / (poly.mass / count / poly.density(r)) ** (1 / 3)
        core = poly.enclosed_mass(r) / poly.mass <= q_max
        assert ratio[core].min() > lo * d_fcc
        assert np.median(ratio[core]) == pytest.approx(d_fcc, rel=0.05)
        assert ratio.min() > 0.1  # envelope of n = 2.5: tangentially compressed, never coincident


def test_placement_speed_and_accuracy_at_1e5():
    poly = build_polytrope(2.5, M_PLANET, R_PLANET, G_SI)
    t0 = time.perf_counter()
    pos = place_particles(poly, 100_000, seed=0)
    elapsed = time.perf_counter() - t0
    assert elapsed < 2.0
    assert _enclosed_deviation(poly, pos) <= 1e-5 + 1e-12
    assert np.all(np.linalg.norm(pos, axis=1) < R_PLANET)
