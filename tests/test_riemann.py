"""Tests of the exact Riemann solver (warpsph.verify.exact.riemann) against Toro's tables and physics.

Reference: E. F. Toro, Riemann Solvers and Numerical Methods for Fluid Dynamics, 3rd ed., ch. 4,
Tables 4.1 (initial data) and 4.2 (exact star states). All problems use gamma = 1.4.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from warpsph.verify.exact.riemann import GasState, RiemannSolution, l1_errors

GAMMA = 1.4
VACUUM = GasState(0.0, 0.0, 0.0)


def _solve(left, right, x0=0.0):
    return RiemannSolution(GasState(*left), GasState(*right), GAMMA, x0=x0)


def _rounding_tolerance(tabulated: str) -> float:
    """Half a unit in the last printed decimal: the rounding error of a tabulated value."""
    decimals = len(tabulated.partition(".")[2])
    return 0.5 * 10.0**-decimals


# Table values are strings so that each one carries its own printed precision.
# (left, right, p*, u*, rho*L, rho*R); Toro Table 4.1 (data) and Table 4.2 (star values).
STAR_TABLE = {
    "toro1_sod": ((1, 0, 1), (0.125, 0, 0.1), "0.30313", "0.92745", "0.42632", "0.26557"),
    "toro2": ((1, -2, 0.4), (1, 2, 0.4), "0.00189", "0.00000", "0.02185", "0.02185"),
    "toro3": ((1, 0, 1000), (1, 0, 0.01), "460.894", "19.5975", "0.57506", "5.99924"),
    "toro4": ((1, 0, 0.01), (1, 0, 100), "46.0950", "-6.19633", "5.99242", "0.57511"),
}
TORO5_TABLE = ("1691.64", "8.68975", "14.2823", "31.0426")
TORO5_DATA = ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950))


def _assert_tabulated(value: float, tabulated: str) -> None:
    # 1e-12 relative allows for the floating-point rounding of our own value.
    tol = _rounding_tolerance(tabulated) + 1e-12 * abs(value)
    assert abs(value - float(tabulated)) <= tol, (value, tabulated, tol)


def _assert_star_state(solution, p, u, rho_l, rho_r) -> None:
    _assert_tabulated(solution.p_star, p)
    _assert_tabulated(solution.u_star, u)
    _assert_tabulated(solution.rho_star_left, rho_l)
    _assert_tabulated(solution.rho_star_right, rho_r)


# --------------------------------------------------------------------------------------------
# Tabulated star states
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", STAR_TABLE)
def test_star_state_matches_toro_table(name):
    # Tolerance: the table's rounding, half a unit in each value's last printed digit.
    left, right, *star = STAR_TABLE[name]
    _assert_star_state(_solve(left, right), *star)


def test_sod_shock_speed_and_rarefaction_head():
    # 1.75216 is printed with 5 decimals -> rounding tolerance 5e-6. The head speed is -a_L
    # exactly (Toro eq. 4.55), a_L = sqrt(1.4): closed form, so 1e-14 relative.
    speeds = _solve((1, 0, 1), (0.125, 0, 0.1)).wave_speeds()
    assert list(speeds) == ["left_head", "left_tail", "contact", "right_shock"]
    _assert_tabulated(speeds["right_shock"], "1.75216")
    assert speeds["left_head"] == pytest.approx(-math.sqrt(1.4), rel=1e-14)


def test_lab_tube_star_state():
    # docs/physics.md values, 5 decimals -> rounding tolerance 5e-6.
    solution = _solve((1, 0, 1), (0.25, 0, 0.1795))
    _assert_tabulated(solution.p_star, "0.42935")
    _assert_tabulated(solution.u_star, "0.67310")


def test_toro5_from_unrounded_test3_and_test4_star_states():
    # Toro's test 5 collides the shocked states of tests 3 and 4. Table 4.2 was evidently
    # computed from the unrounded states: built from our own test 3/4 star states, every value
    # agrees with the table to its rounding (half a unit in the last digit).
    t3 = _solve((1, 0, 1000), (1, 0, 0.01))
    t4 = _solve((1, 0, 0.01), (1, 0, 100))
    left = GasState(t3.rho_star_right, t3.u_star, t3.p_star)
    right = GasState(t4.rho_star_left, t4.u_star, t4.p_star)
    _assert_star_state(RiemannSolution(left, right, GAMMA), *TORO5_TABLE)


def test_toro5_from_printed_table_4_1_data():
    # The data printed in Table 4.1 are the test 3/4 states rounded to 6 significant digits
    # (relative error <= 5e-6 each); that moves the star state by up to ~4e-6 relative
    # (p* = 1691.647 against the tabulated 1691.64), so compare at 1e-5 relative.
    solution = _solve(*TORO5_DATA)
    p, u, rho_l, rho_r = (float(v) for v in TORO5_TABLE)
    assert solution.p_star == pytest.approx(p, rel=1e-5)
    assert solution.u_star == pytest.approx(u, rel=1e-5)
    assert solution.rho_star_left == pytest.approx(rho_l, rel=1e-5)
    assert solution.rho_star_right == pytest.approx(rho_r, rel=1e-5)
    assert list(solution.wave_speeds()) == ["left_shock", "contact", "right_shock"]


def test_wave_pattern_of_each_toro_test():
    patterns = {
        "toro2": ["left_head", "left_tail", "contact", "right_tail", "right_head"],
        "toro3": ["left_head", "left_tail", "contact", "right_shock"],
        "toro4": ["left_shock", "contact", "right_tail", "right_head"],
    }
    for name, keys in patterns.items():
        left, right, *_ = STAR_TABLE[name]
        speeds = _solve(left, right).wave_speeds()
        assert list(speeds) == keys
        values = list(speeds.values())
        assert values == sorted(values), (name, speeds)


# --------------------------------------------------------------------------------------------
# Physics checks independent of the tables
# --------------------------------------------------------------------------------------------


def _conserved(rho, u, p):
    """Mass, momentum and total energy densities (rho, rho u, p/(gamma-1) + rho u^2/2)."""
    return np.stack([rho, rho * u, p / (GAMMA - 1.0) + 0.5 * rho * u**2])


def _flux(state: GasState):
    """Euler flux (rho u, rho u^2 + p, u (E + p)) of a constant state."""
    rho, u, p = state.density, state.velocity, state.pressure
    _, momentum, energy = _conserved(rho, u, p)
    return np.array([rho * u, momentum * u + p, u * (energy + p)])


CONSERVATION_CASES = {
    "sod": ((1, 0, 1), (0.125, 0, 0.1)),
    "lab": ((1, 0, 1), (0.25, 0, 0.1795)),
    "toro2": ((1, -2, 0.4), (1, 2, 0.4)),
    "toro3": ((1, 0, 1000), (1, 0, 0.01)),
    "toro4": ((1, 0, 0.01), (1, 0, 100)),
    "toro5": TORO5_DATA,
    "vacuum_generation": ((1, -5, 0.4), (1, 5, 0.4)),
    "right_vacuum": ((1, 0.5, 1), (0, 0, 0)),
    "left_vacuum": ((0, 0, 0), (1, -0.3, 2)),
}


@pytest.mark.parametrize("name", CONSERVATION_CASES)
def test_sampled_solution_conserves_mass_momentum_energy(name):
    left, right = (GasState(*s) for s in CONSERVATION_CASES[name])
    half_width, x0 = 1.0, 0.1
    solution = RiemannSolution(left, right, GAMMA, x0=x0)
    # Choose t so that every wave stays inside the box: then only the constant boundary
    # fluxes change the integrals, d/dt int U dx = F(U_left) - F(U_right).
    fastest = max(abs(s) for s in solution.wave_speeds().values())
    t = 0.5 * (half_width - abs(x0)) / fastest
    n = 1_000_000
    dx = 2.0 * half_width / n
    x = -half_width + (np.arange(n) + 0.5) * dx
    s = solution.sample(x, t)
    u_now = _conserved(s["density"], s["velocity"], s["pressure"])
    integral_now = u_now.sum(axis=1) * dx
    u_left = _conserved(left.density, left.velocity, left.pressure)
    u_right = _conserved(right.density, right.velocity, right.pressure)
    initial = (x0 + half_width) * u_left + (half_width - x0) * u_right  # exact
    expected = initial + t * (_flux(left) - _flux(right))
    # Midpoint quadrature: a discontinuity inside a cell costs at most dx |jump| <= 2 dx max|U|,
    # and there are at most three (two shocks and the contact): 6 dx max|U|. The fans (smooth,
    # with kinks at their edges) add only O(dx^2). A wrong star state would show up at O(t).
    tol = 6.0 * dx * np.abs(u_now).max(axis=1) + 1e-12
    np.testing.assert_array_less(np.abs(integral_now - expected), tol)


def _shock_jumps(solution, shock_speed, t=0.3):
    """Shock-frame fluxes of mass, momentum and energy just ahead of and behind a shock."""
    delta = 1e-9 * t
    x = np.array([shock_speed * t - delta, shock_speed * t + delta]) + solution.x0
    s = solution.sample(x, t)
    w = s["velocity"] - shock_speed
    rho, p, e = s["density"], s["pressure"], s["internal_energy"]
    mass = rho * w
    momentum = rho * w**2 + p
    energy = rho * w * (e + p / rho + 0.5 * w**2)
    return mass, momentum, energy, rho


@pytest.mark.parametrize(
    "name, key",
    [("sod", "right_shock"), ("toro4", "left_shock"), ("toro5", "left_shock"), ("toro5", "right_shock")],
)
def test_rankine_hugoniot_across_shock(name, key):
    left, right = CONSERVATION_CASES[name]
    solution = _solve(left, right)
    mass, momentum, energy, rho = _shock_jumps(solution, solution.wave_speeds()[key])
    assert rho[0] != pytest.approx(rho[1], rel=1e-3)  # we really straddle a jump
    # The shock relations (Toro eqs. 4.50, 4.52, 4.57, 4.59) are exact for the star pressure,
    # and u* satisfies f(p*) = 0 to the Newton tolerance 1e-12; 1e-10 relative leaves room for
    # rounding in the differences u - S.
    assert mass[0] == pytest.approx(mass[1], rel=1e-10)
    assert momentum[0] == pytest.approx(momentum[1], rel=1e-10)
    assert energy[0] == pytest.approx(energy[1], rel=1e-10)


def test_contact_carries_only_a_density_jump():
    solution = _solve((1, 0, 1), (0.125, 0, 0.1))
    t = 0.2
    x = solution.u_star * t + np.array([-1e-9, 1e-9])
    s = solution.sample(x, t)
    # p and u are the same star values on both sides (exact copies).
    assert s["pressure"][0] == s["pressure"][1] == solution.p_star
    assert s["velocity"][0] == s["velocity"][1] == solution.u_star
    assert s["density"][0] == solution.rho_star_left
    assert s["density"][1] == solution.rho_star_right


@pytest.mark.parametrize(
    "left, right, side",
    [
        ((1, 0, 1), (0.125, 0, 0.1), "left"),
        ((1, 0, 0.01), (1, 0, 100), "right"),
        ((1, -5, 0.4), (1, 5, 0.4), "left"),
        ((1, -5, 0.4), (1, 5, 0.4), "right"),
    ],
)
def test_rarefaction_fan_interior(left, right, side):
    # Inside a centred fan: entropy p/rho^gamma and the Riemann invariant u -+ 2a/(gamma-1)
    # equal their values in the data state, and the fan characteristic u -+ a equals x/t.
    # These are closed-form identities, so only rounding (1e-12 relative) separates them.
    solution = _solve(left, right)
    speeds = solution.wave_speeds()
    tail = "tail" if not solution.vacuum else "vacuum_front"
    head_speed, tail_speed = speeds[f"{side}_head"], speeds[f"{side}_{tail}"]
    t = 0.25
    xi = np.linspace(head_speed, tail_speed, 41)[1:-1]
    s = solution.sample(xi * t, t)
    rho, u, p = s["density"], s["velocity"], s["pressure"]
    a = np.sqrt(GAMMA * p / rho)
    state = GasState(*(left if side == "left" else right))
    a_k = math.sqrt(GAMMA * state.pressure / state.density)
    sign = 1.0 if side == "left" else -1.0
    np.testing.assert_allclose(p / rho**GAMMA, state.pressure / state.density**GAMMA, rtol=1e-12)
    np.testing.assert_allclose(
        u + sign * 2 * a / (GAMMA - 1),
        state.velocity + sign * 2 * a_k / (GAMMA - 1),
        rtol=1e-12,
        atol=1e-12,
    )
    np.testing.assert_allclose(u - sign * a, xi, rtol=1e-12, atol=1e-12)
    assert np.all(np.diff(rho) < 0)  # density falls monotonically from head to tail


def test_sample_regions_of_sod_at_t02():
    solution = _solve((1, 0, 1), (0.125, 0, 0.1))
    t = 0.2
    x = np.array([-0.5, -0.2, 0.1, 0.25, 0.4])  # left, fan, star L, star R, right state
    s = solution.sample(x, t)
    np.testing.assert_array_equal(
        s["density"][[0, 2, 3, 4]], [1.0, solution.rho_star_left, solution.rho_star_right, 0.125]
    )
    np.testing.assert_array_equal(s["pressure"][[0, 2, 3, 4]], [1.0, solution.p_star, solution.p_star, 0.1])
    assert solution.p_star < s["pressure"][1] < 1.0
    # e = p / ((gamma-1) rho) in every region (same arithmetic -> 1e-15 relative).
    np.testing.assert_allclose(s["internal_energy"], s["pressure"] / (0.4 * s["density"]), rtol=1e-15)


def test_mirror_symmetry():
    # Reflecting x -> -x (and u -> -u) swaps the states; the solver must agree with itself.
    # The two solves differ only in the order of floating-point sums: 1e-12 relative.
    left, right = (1, 0.3, 1), (0.125, -0.2, 0.1)
    direct = _solve(left, right)
    mirrored = _solve((right[0], -right[1], right[2]), (left[0], -left[1], left[2]))
    x = np.linspace(-0.9, 0.9, 997)
    a, b = direct.sample(x, 0.3), mirrored.sample(-x, 0.3)
    # Skip points within 1e-9 of a discontinuity, where rounding may flip the side.
    speeds = np.array(list(direct.wave_speeds().values()))
    keep = np.min(np.abs(x[:, None] / 0.3 - speeds[None, :]), axis=1) > 1e-9
    for key in ("density", "pressure", "internal_energy"):
        np.testing.assert_allclose(a[key][keep], b[key][keep], rtol=1e-12)
    np.testing.assert_allclose(a["velocity"][keep], -b["velocity"][keep], rtol=1e-12, atol=1e-14)


def test_sample_keeps_shape_and_accepts_scalars():
    solution = _solve((1, 0, 1), (0.125, 0, 0.1))
    x = np.linspace(-0.5, 0.5, 12).reshape(3, 4)
    s = solution.sample(x, 0.2)
    assert set(s) == {"density", "velocity", "pressure", "internal_energy"}
    assert all(v.shape == (3, 4) for v in s.values())
    np.testing.assert_array_equal(s["density"].ravel(), solution.sample(x.ravel(), 0.2)["density"])
    assert solution.sample(-0.5, 0.2)["density"].shape == ()
    assert float(solution.sample(-0.5, 0.2)["density"]) == 1.0


def test_x0_shifts_the_solution():
    a = _solve((1, 0, 1), (0.125, 0, 0.1))
    b = _solve((1, 0, 1), (0.125, 0, 0.1), x0=0.3)
    x = np.linspace(-0.5, 0.5, 101)
    # Shifted positions reproduce the same xi up to one rounding of x + 0.3.
    np.testing.assert_allclose(b.sample(x + 0.3, 0.2)["density"][3:-3], a.sample(x, 0.2)["density"][3:-3], rtol=1e-12)


def _assert_wave_connects(state: GasState, p_star, u_star, rho_star, side, speeds):
    """The star state is reachable from the data state through the side's wave.

    Shock: Rankine-Hugoniot mass and momentum balance in the shock frame. Rarefaction: the
    isentrope p/rho^gamma and the Riemann invariant u -+ 2a/(gamma-1) (Toro sec. 4.4).
    """
    rho, u, p = state.density, state.velocity, state.pressure
    if f"{side}_shock" in speeds:
        s = speeds[f"{side}_shock"]
        momentum = rho * (u - s) ** 2 + p
        # Exact relations evaluated at p*, u* with f(p*) = 0 to 1e-12: 1e-10 of the flux scale.
        assert rho * (u - s) == pytest.approx(rho_star * (u_star - s), abs=1e-10 * momentum)
        assert momentum == pytest.approx(rho_star * (u_star - s) ** 2 + p_star, rel=1e-10)
    else:
        sign = 1.0 if side == "left" else -1.0
        a, a_star = math.sqrt(GAMMA * p / rho), math.sqrt(GAMMA * p_star / rho_star)
        assert p_star / rho_star**GAMMA == pytest.approx(p / rho**GAMMA, rel=1e-10)
        invariant = u + sign * 2 * a / (GAMMA - 1)
        assert u_star + sign * 2 * a_star / (GAMMA - 1) == pytest.approx(invariant, rel=1e-10, abs=1e-10 * (abs(u) + a))


def test_random_states_star_region_connects_to_both_data_states():
    # Wide random data (densities over 4 decades, pressures over 6) exercise all three
    # initial-guess branches and all four wave patterns; each star state must satisfy the
    # wave relations on both sides.
    rng = np.random.default_rng(20240611)
    checked = 0
    for _ in range(300):
        left = GasState(10 ** rng.uniform(-2, 2), rng.uniform(-3, 3), 10 ** rng.uniform(-3, 3))
        right = GasState(10 ** rng.uniform(-2, 2), rng.uniform(-3, 3), 10 ** rng.uniform(-3, 3))
        solution = RiemannSolution(left, right, GAMMA)
        if solution.vacuum:
            continue
        speeds = solution.wave_speeds()
        values = list(speeds.values())
        assert values == sorted(values)
        _assert_wave_connects(left, solution.p_star, solution.u_star, solution.rho_star_left, "left", speeds)
        _assert_wave_connects(right, solution.p_star, solution.u_star, solution.rho_star_right, "right", speeds)
        checked += 1
    assert checked > 200


# --------------------------------------------------------------------------------------------
# Vacuum
# --------------------------------------------------------------------------------------------


def test_vacuum_generation_gives_finite_values_and_an_empty_middle():
    # 2(a_L + a_R)/(gamma-1) = 7.48 < u_R - u_L = 10: the pressure positivity condition fails.
    with warnings.catch_warnings(), np.errstate(divide="raise", invalid="raise", over="raise"):
        warnings.simplefilter("error")
        solution = _solve((1, -5, 0.4), (1, 5, 0.4))
        t = 0.1
        x = np.linspace(-1.0, 1.0, 2001)
        s = solution.sample(x, t)
        speeds = solution.wave_speeds()
    assert solution.vacuum
    assert solution.p_star == 0.0
    assert math.isnan(solution.rho_star_left) and math.isnan(solution.rho_star_right)
    assert math.isnan(solution.u_star)
    for value in s.values():
        assert np.all(np.isfinite(value))
    # Vacuum fronts S*_L = u_L + 2 a_L/(gamma-1), S*_R = u_R - 2 a_R/(gamma-1) (Toro 4.6.3).
    a = math.sqrt(1.4 * 0.4)
    assert speeds["left_vacuum_front"] == pytest.approx(-5 + 2 * a / 0.4, rel=1e-14)
    assert speeds["right_vacuum_front"] == pytest.approx(5 - 2 * a / 0.4, rel=1e-14)
    inside = np.abs(x / t) < speeds["right_vacuum_front"]
    assert inside.sum() > 100
    for key in ("density", "pressure", "internal_energy"):
        assert np.all(s[key][inside] == 0.0)
    assert np.all(s["density"][~inside] > 0.0)
    # In vacuum the reported velocity is x/t, continuous with the fans.
    np.testing.assert_allclose(s["velocity"][inside], x[inside] / t, rtol=1e-12, atol=1e-12)
    # Density vanishes continuously at the front (the fan profile goes like distance^5).
    near = solution.sample(np.array([speeds["left_vacuum_front"] - 1e-3]) * t, t)
    assert 0.0 < near["density"][0] < 1e-9


def test_pressure_positivity_boundary():
    # Just below the critical velocity difference the star pressure is tiny but positive;
    # exactly at it the middle state is vacuum (p* = 0).
    a = math.sqrt(1.4 * 0.4)
    critical_u = 2 * a / 0.4  # each side moves away at half of 2(a_L + a_R)/(gamma-1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        near = _solve((1, -0.999 * critical_u, 0.4), (1, 0.999 * critical_u, 0.4))
        at = _solve((1, -critical_u, 0.4), (1, critical_u, 0.4))
    assert not near.vacuum
    # Two symmetric rarefactions: p* = p_K (1 - du/du_crit)^(2 gamma/(gamma-1)) = 0.4e-21
    # (Toro eq. 4.46, exact here). 1 - 0.999 carries a relative rounding error ~1e-13,
    # raised to the 7th power: 1e-9 relative is ample.
    assert near.p_star == pytest.approx(0.4 * 0.001**7, rel=1e-9)
    assert at.vacuum and at.p_star == 0.0


@pytest.mark.parametrize("vacuum_side", ["right", "left"])
def test_vacuum_initial_state(vacuum_side):
    gas = GasState(1.0, 0.0, 1.0)
    left, right = (gas, VACUUM) if vacuum_side == "right" else (VACUUM, gas)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        solution = RiemannSolution(left, right, GAMMA)
        x = np.linspace(-1.5, 1.5, 3001)
        s = solution.sample(x, 0.2)
    front_speed = 2 * math.sqrt(1.4) / 0.4  # u + 2a/(gamma-1), Toro 4.6.1
    sign = 1.0 if vacuum_side == "right" else -1.0
    speeds = solution.wave_speeds()
    assert speeds[f"{'left' if sign > 0 else 'right'}_vacuum_front"] == pytest.approx(sign * front_speed, rel=1e-14)
    empty = sign * x / 0.2 > front_speed
    assert empty.any() and np.all(s["density"][empty] == 0.0)
    assert np.all(s["density"][~empty] > 0.0)
    assert np.all(np.isfinite(s["internal_energy"]))


# --------------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, word",
    [
        ((-1.0, 0, 1), "density"),
        ((1, 0, -0.5), "pressure"),
        ((1, 0, 0), "pressure"),
        ((0, 0, 1), "density"),
        ((float("nan"), 0, 1), "density"),
        ((1, float("inf"), 1), "velocity"),
    ],
)
def test_gas_state_rejects_bad_values(args, word):
    with pytest.raises(ValueError, match=word):
        GasState(*args)


@pytest.mark.parametrize("gamma", [1.0, 0.5, float("nan")])
def test_rejects_bad_gamma(gamma):
    with pytest.raises(ValueError, match="gamma"):
        RiemannSolution(GasState(1, 0, 1), GasState(0.125, 0, 0.1), gamma)


def test_rejects_bad_time_and_double_vacuum():
    solution = _solve((1, 0, 1), (0.125, 0, 0.1))
    for t in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="t must"):
            solution.sample(np.zeros(3), t)
    with pytest.raises(ValueError, match="vacuum"):
        RiemannSolution(VACUUM, VACUUM, GAMMA)


# --------------------------------------------------------------------------------------------
# l1_errors
# --------------------------------------------------------------------------------------------


def _sod_particles(n=400):
    solution = _solve((1, 0, 1), (0.125, 0, 0.1))
    x = np.linspace(-0.5, 0.5, n)
    return solution, x, solution.sample(x, 0.2)


def test_l1_errors_zero_for_exact_solution():
    solution, x, s = _sod_particles()
    errors = l1_errors(x, s["density"], s["velocity"], s["pressure"], s["internal_energy"], solution, 0.2)
    assert errors == {"density": 0.0, "velocity": 0.0, "pressure": 0.0, "internal_energy": 0.0}


def test_l1_errors_known_perturbation_and_window():
    solution, x, s = _sod_particles()
    inside = (x > -0.4) & (x < 0.4)
    signs = np.where(np.arange(x.size) % 2 == 0, 1.0, -1.0)
    density = s["density"] + 0.01
    velocity = s["velocity"] + 0.02 * signs  # |error| = 0.02 whatever the sign
    pressure = s["pressure"].copy()
    pressure[~inside] += 100.0  # outside the window: must not count
    energy = s["internal_energy"] + np.where(np.arange(x.size) % 4 == 0, 0.4, 0.0)
    errors = l1_errors(x, density, velocity, pressure, energy, solution, 0.2)
    # Differences of O(1) numbers: exact up to a few ulps, hence 1e-12.
    assert errors["density"] == pytest.approx(0.01, rel=1e-12)
    assert errors["velocity"] == pytest.approx(0.02, rel=1e-12)
    assert errors["pressure"] == 0.0
    expected_energy = 0.4 * np.mean((np.arange(x.size) % 4 == 0)[inside])
    assert errors["internal_energy"] == pytest.approx(expected_energy, rel=1e-12)
    # A narrower window picks only the unperturbed-pressure particles too.
    narrow = l1_errors(x, density, velocity, pressure, energy, solution, 0.2, window=(0.0, 0.1))
    assert narrow["density"] == pytest.approx(0.01, rel=1e-12)


def test_l1_errors_rejects_empty_window_and_bad_shapes():
    solution, x, s = _sod_particles()
    args = (s["density"], s["velocity"], s["pressure"], s["internal_energy"])
    with pytest.raises(ValueError, match="window"):
        l1_errors(x, *args, solution, 0.2, window=(0.6, 0.9))
    with pytest.raises(ValueError, match="density"):
        l1_errors(x, s["density"][:-1], *args[1:], solution, 0.2)
    with pytest.raises(ValueError, match="1-D"):
        l1_errors(x.reshape(20, 20), *args, solution, 0.2)
