"""Exact solution of the Riemann problem for the 1-D Euler equations of an ideal gas.

Reference: E. F. Toro, *Riemann Solvers and Numerical Methods for Fluid Dynamics*, 3rd ed.
(Springer 2009), chapter 4. Equation numbers below are Toro's.

The solution is self-similar in xi = (x - x0)/t. It consists of a left-facing wave (shock or
rarefaction), a contact discontinuity moving at u*, and a right-facing wave; between the outer
waves lies the star region with pressure p* and velocity u*. When the pressure positivity
condition fails, or one initial state is vacuum, the star region is replaced by vacuum (Toro 4.6).

Only the left-facing wave is sampled directly (eqs. 4.50-4.56). The right-facing wave is the
mirror image of a left-facing one under x -> -x, u -> -u, which maps Toro's right-wave formulas
(4.57-4.63) onto the left-wave ones; :func:`_mirror` does that reflection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["GasState", "RiemannSolution", "l1_errors"]

_NEWTON_TOLERANCE = 1e-12  # relative pressure change, Toro's CHA criterion (sec. 4.3.2)
_NEWTON_MAX_ITERATIONS = 200
_EPS = float(np.finfo(float).eps)
_QUANTITIES = ("density", "velocity", "pressure", "internal_energy")


@dataclass(frozen=True)
class GasState:
    """One side of the initial discontinuity: primitive variables (rho, u, p).

    ``density == pressure == 0`` describes a vacuum state (Toro 4.6.1, 4.6.2); its velocity is
    ignored. Otherwise density and pressure must both be positive and finite.
    """

    density: float
    velocity: float
    pressure: float

    def __post_init__(self) -> None:
        for name in ("density", "velocity", "pressure"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f"GasState {name} must be finite, got {value!r}")
            object.__setattr__(self, name, value)
        if self.is_vacuum:
            return
        for name in ("density", "pressure"):
            value = getattr(self, name)
            if value <= 0.0:
                raise ValueError(
                    f"GasState {name} must be positive (or density and pressure both 0 for vacuum), got {value!r}"
                )

    @property
    def is_vacuum(self) -> bool:
        return self.density == 0.0 and self.pressure == 0.0


def _check_gamma(gamma: float) -> float:
    gamma = float(gamma)
    if not (math.isfinite(gamma) and gamma > 1.0):
        raise ValueError(f"gamma must be a finite number > 1, got {gamma!r}")
    return gamma


def _sound_speed(state: GasState, gamma: float) -> float:
    """Ideal-gas sound speed a = sqrt(gamma p / rho); 0 for vacuum."""
    if state.is_vacuum:
        return 0.0
    return math.sqrt(gamma * state.pressure / state.density)


def _mirror(state: GasState) -> GasState:
    """Reflect a state under x -> -x (velocity changes sign)."""
    return GasState(state.density, -state.velocity, state.pressure)


# --------------------------------------------------------------------------------------------
# Star pressure
# --------------------------------------------------------------------------------------------


def _pressure_function(p: float, state: GasState, gamma: float) -> float:
    """f_K(p): velocity change across the wave facing side K as a function of p* = p.

    Shock branch (p > p_K): f_K = (p - p_K) sqrt(A_K/(p + B_K)), A_K = 2/((gamma+1) rho_K),
    B_K = (gamma-1)/(gamma+1) p_K. Rarefaction branch (p <= p_K):
    f_K = 2 a_K/(gamma-1) [(p/p_K)^((gamma-1)/(2 gamma)) - 1]. Toro eqs. 4.6-4.8.
    """
    p_k = state.pressure
    if p > p_k:
        a_coef = 2.0 / ((gamma + 1.0) * state.density)
        b_coef = (gamma - 1.0) / (gamma + 1.0) * p_k
        return (p - p_k) * math.sqrt(a_coef / (p + b_coef))
    a_k = _sound_speed(state, gamma)
    if p == 0.0:
        return -2.0 * a_k / (gamma - 1.0)
    # expm1 avoids the cancellation in (p/p_K)^z - 1 when p is close to p_K or z is small.
    z = (gamma - 1.0) / (2.0 * gamma)
    return 2.0 * a_k / (gamma - 1.0) * math.expm1(z * math.log(p / p_k))


def _pressure_function_derivative(p: float, state: GasState, gamma: float) -> float:
    """f_K'(p) (Toro eq. 4.37); needs p > 0 (it diverges like p^(-(gamma+1)/(2 gamma)) at 0).

    Shock: sqrt(A_K/(B_K + p)) [1 - (p - p_K)/(2(B_K + p))].
    Rarefaction: (p/p_K)^(-(gamma+1)/(2 gamma)) / (rho_K a_K).
    """
    p_k = state.pressure
    if p > p_k:
        a_coef = 2.0 / ((gamma + 1.0) * state.density)
        b_coef = (gamma - 1.0) / (gamma + 1.0) * p_k
        return math.sqrt(a_coef / (p + b_coef)) * (1.0 - 0.5 * (p - p_k) / (p + b_coef))
    a_k = _sound_speed(state, gamma)
    return (p / p_k) ** (-(gamma + 1.0) / (2.0 * gamma)) / (state.density * a_k)


def _two_rarefaction_numerator(left: GasState, right: GasState, gamma: float) -> float:
    """a_L + a_R - (gamma-1)/2 (u_R - u_L): positive iff the pressure positivity condition
    (Delta u)_crit = 2(a_L + a_R)/(gamma-1) > u_R - u_L holds (Toro sec. 4.3.1, eq. 4.82)."""
    a_l, a_r = _sound_speed(left, gamma), _sound_speed(right, gamma)
    return a_l + a_r - 0.5 * (gamma - 1.0) * (right.velocity - left.velocity)


def _generates_vacuum(left: GasState, right: GasState, gamma: float) -> bool:
    """True when the data violate the pressure positivity condition (Toro sec. 4.6.3).

    Data within rounding of the critical velocity difference count as vacuum: their star
    pressure from eq. 4.46 would be below (4 eps)^(2 gamma/(gamma-1)) p_K (~1e-105 p_K for
    gamma = 1.4).
    """
    a_sum = _sound_speed(left, gamma) + _sound_speed(right, gamma)
    return _two_rarefaction_numerator(left, right, gamma) <= 4.0 * _EPS * a_sum


def _two_rarefaction_pressure(left: GasState, right: GasState, gamma: float) -> float:
    """p_TR = [(a_L + a_R - (gamma-1)/2 Delta u) / (a_L/p_L^z + a_R/p_R^z)]^(1/z),
    z = (gamma-1)/(2 gamma) (Toro eq. 4.46); exact when both waves are rarefactions."""
    z = (gamma - 1.0) / (2.0 * gamma)
    a_l, a_r = _sound_speed(left, gamma), _sound_speed(right, gamma)
    numerator = _two_rarefaction_numerator(left, right, gamma)
    return (numerator / (a_l / left.pressure**z + a_r / right.pressure**z)) ** (1.0 / z)


def _two_shock_pressure(left: GasState, right: GasState, p0: float, gamma: float) -> float:
    """p_TS = (g_L p_L + g_R p_R - Delta u)/(g_L + g_R), g_K = sqrt(A_K/(p0 + B_K))
    (Toro eq. 4.48)."""

    def g(state: GasState) -> float:
        a_coef = 2.0 / ((gamma + 1.0) * state.density)
        b_coef = (gamma - 1.0) / (gamma + 1.0) * state.pressure
        return math.sqrt(a_coef / (p0 + b_coef))

    g_l, g_r = g(left), g(right)
    du = right.velocity - left.velocity
    return (g_l * left.pressure + g_r * right.pressure - du) / (g_l + g_r)


def _initial_pressure_guess(left: GasState, right: GasState, gamma: float) -> float:
    """Toro's adaptive guess for p* (sec. 9.5.1, with Q_user = 2).

    PVRS p_PV = (p_L + p_R)/2 - (u_R - u_L)(rho_L + rho_R)(a_L + a_R)/8 (eq. 4.47), clipped at
    0, when p_max/p_min <= 2 and p_min <= p_PV <= p_max; otherwise two-rarefaction p_TR
    (eq. 4.46) if p_PV < p_min, else two-shock p_TS (eq. 4.48) evaluated at p_PV.
    """
    a_l, a_r = _sound_speed(left, gamma), _sound_speed(right, gamma)
    du = right.velocity - left.velocity
    p_min, p_max = sorted((left.pressure, right.pressure))
    p_pv = 0.5 * (left.pressure + right.pressure) - 0.125 * du * (left.density + right.density) * (a_l + a_r)
    p_pv = max(0.0, p_pv)
    if p_max / p_min <= 2.0 and p_min <= p_pv <= p_max:
        return p_pv
    if p_pv < p_min:
        return _two_rarefaction_pressure(left, right, gamma)
    return _two_shock_pressure(left, right, p_pv, gamma)


def _pressure_equation(p: float, left: GasState, right: GasState, gamma: float):
    """f(p) = f_L(p) + f_R(p) + (u_R - u_L) (Toro eq. 4.5), f'(p), and the size of the terms
    summed (for judging when f is zero to rounding)."""
    f_l, f_r = _pressure_function(p, left, gamma), _pressure_function(p, right, gamma)
    df = _pressure_function_derivative(p, left, gamma) + _pressure_function_derivative(p, right, gamma)
    du = right.velocity - left.velocity
    return f_l + f_r + du, df, abs(f_l) + abs(f_r) + abs(du)


def _solve_star_pressure(left: GasState, right: GasState, gamma: float) -> float:
    """Root p* > 0 of f(p) = 0 (Toro eq. 4.5), assuming the data generate no vacuum.

    If f(p_min) >= 0 both waves are rarefactions and p* = p_TR (eq. 4.46) exactly; this closed
    form also covers data close to vacuum generation, where p* can be ~1e-20 p_K and Newton's
    method on p is slow and inaccurate (f ~ p^((gamma-1)/(2 gamma)) near 0). Otherwise
    p* > p_min and Newton-Raphson p_k = p_{k-1} - f/f' (Toro sec. 4.3.2) from the adaptive guess
    runs until the relative change 2|p_k - p_{k-1}|/(p_k + p_{k-1}) (Toro's CHA) is below 1e-12,
    or f(p) is zero to rounding, or the bracket below is narrower than 1e-12 relative.
    f is increasing and concave (Toro sec. 4.3.1), so only a step from the right of the root can
    overshoot; the iteration keeps a bracket [lo, hi], lo = p_min at first, and bisects whenever
    a (not yet converged) Newton step leaves it.
    """
    p_min = min(left.pressure, right.pressure)
    f_min = (
        _pressure_function(p_min, left, gamma)
        + _pressure_function(p_min, right, gamma)
        + (right.velocity - left.velocity)
    )
    if f_min >= 0.0:
        return _two_rarefaction_pressure(left, right, gamma)
    lo, hi = p_min, math.inf
    p = max(_initial_pressure_guess(left, right, gamma), p_min)
    for _ in range(_NEWTON_MAX_ITERATIONS):
        f, df, scale = _pressure_equation(p, left, right, gamma)
        if abs(f) <= 4.0 * _EPS * scale:
            return p
        if f < 0.0:
            lo = p
        else:
            hi = p
        p_new = p - f / df
        if p_new > 0.0 and 2.0 * abs(p_new - p) / (p_new + p) < _NEWTON_TOLERANCE:
            return p_new
        if not lo < p_new < hi:  # only after a step from the right, so hi is finite
            if hi - lo <= _NEWTON_TOLERANCE * lo:  # bracket as narrow as the tolerance
                return 0.5 * (lo + hi)
            p_new = 0.5 * (lo + hi)
        p = p_new
    raise RuntimeError(
        f"star pressure did not converge in {_NEWTON_MAX_ITERATIONS} iterations "
        f"(left={left}, right={right}, gamma={gamma})"
    )


def _star_velocity(p_star: float, left: GasState, right: GasState, gamma: float) -> float:
    """u* = (u_L + u_R)/2 + (f_R(p*) - f_L(p*))/2 (Toro eq. 4.9)."""
    f_l, f_r = _pressure_function(p_star, left, gamma), _pressure_function(p_star, right, gamma)
    return 0.5 * (left.velocity + right.velocity) + 0.5 * (f_r - f_l)


def _star_density(p_star: float, state: GasState, gamma: float) -> float:
    """Density behind the wave facing ``state``.

    Shock (p* > p_K): Toro eq. 4.50 (left) / 4.57 (right). Rarefaction: isentropic,
    rho_K (p*/p_K)^(1/gamma), Toro eq. 4.53 / 4.60.
    """
    ratio = p_star / state.pressure
    if p_star > state.pressure:
        mu = (gamma - 1.0) / (gamma + 1.0)
        return state.density * (ratio + mu) / (mu * ratio + 1.0)
    return state.density * ratio ** (1.0 / gamma)


# --------------------------------------------------------------------------------------------
# One left-facing wave
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _LeftFacingWave:
    """A left-facing shock or rarefaction between ``state`` (ahead) and the star state behind.

    For a rarefaction into vacuum p_star = rho_star = 0, u_star is the vacuum front speed and so
    is tail_speed. Speeds that do not apply to the wave type are nan.
    """

    state: GasState
    sound_speed: float
    p_star: float
    u_star: float
    rho_star: float
    is_shock: bool
    shock_speed: float
    head_speed: float
    tail_speed: float


def _shock_speed(state: GasState, p_star: float, gamma: float) -> float:
    """S_L = u_L - a_L sqrt((gamma+1)/(2 gamma) p*/p_L + (gamma-1)/(2 gamma)) (Toro eq. 4.52)."""
    ratio = p_star / state.pressure
    return state.velocity - _sound_speed(state, gamma) * math.sqrt(
        (gamma + 1.0) / (2.0 * gamma) * ratio + (gamma - 1.0) / (2.0 * gamma)
    )


def _rarefaction_speeds(state: GasState, p_star: float, u_star: float, gamma: float) -> tuple[float, float]:
    """Head S_HL = u_L - a_L and tail S_TL = u* - a*_L of a left rarefaction (Toro eq. 4.55).

    a*_L = a_L (p*/p_L)^((gamma-1)/(2 gamma)) (Toro eq. 4.54); it is 0 for a rarefaction into
    vacuum, whose tail is then the vacuum front u*.
    """
    a_k = _sound_speed(state, gamma)
    a_star = a_k * (p_star / state.pressure) ** ((gamma - 1.0) / (2.0 * gamma))
    return state.velocity - a_k, u_star - a_star


def _left_facing_wave(state: GasState, p_star: float, u_star: float, gamma: float) -> _LeftFacingWave:
    is_shock = p_star > state.pressure
    if is_shock:
        shock, head, tail = _shock_speed(state, p_star, gamma), math.nan, math.nan
    else:
        shock = math.nan
        head, tail = _rarefaction_speeds(state, p_star, u_star, gamma)
    return _LeftFacingWave(
        state=state,
        sound_speed=_sound_speed(state, gamma),
        p_star=p_star,
        u_star=u_star,
        rho_star=_star_density(p_star, state, gamma),
        is_shock=is_shock,
        shock_speed=shock,
        head_speed=head,
        tail_speed=tail,
    )


def _vacuum_front_speed(state: GasState, gamma: float) -> float:
    """Front of a left-facing rarefaction into vacuum: u_K + 2 a_K/(gamma-1) (Toro 4.6.1)."""
    return state.velocity + 2.0 * _sound_speed(state, gamma) / (gamma - 1.0)


def _fan_state(xi: np.ndarray, state: GasState, sound_speed: float, gamma: float):
    """State inside a left-facing rarefaction fan at xi = x/t (Toro eq. 4.56).

    rho = rho_L c^(2/(gamma-1)), p = p_L c^(2 gamma/(gamma-1)),
    u = 2/(gamma+1) [a_L + (gamma-1)/2 u_L + xi], with
    c = 2/(gamma+1) + (gamma-1)/((gamma+1) a_L) (u_L - xi). c is clipped at 0, which it reaches
    exactly at a vacuum front, so rounding cannot raise a negative base to a fractional power.
    """
    c = 2.0 / (gamma + 1.0) + (gamma - 1.0) / ((gamma + 1.0) * sound_speed) * (state.velocity - xi)
    c = np.maximum(c, 0.0)
    rho = state.density * c ** (2.0 / (gamma - 1.0))
    u = 2.0 / (gamma + 1.0) * (sound_speed + 0.5 * (gamma - 1.0) * state.velocity + xi)
    p = state.pressure * c ** (2.0 * gamma / (gamma - 1.0))
    return rho, u, p


def _sample_left_facing(xi: np.ndarray, wave: _LeftFacingWave, gamma: float):
    """(rho, u, p) at points xi left of the contact or vacuum front (Toro sec. 4.5).

    Shock: data state ahead of S_L, star state behind. Rarefaction: data state up to the head,
    fan (eq. 4.56) between head and tail, star state behind the tail.
    """
    rho = np.full(xi.shape, wave.state.density)
    u = np.full(xi.shape, wave.state.velocity)
    p = np.full(xi.shape, wave.state.pressure)
    if wave.is_shock:
        star = xi >= wave.shock_speed
    else:
        star = xi >= wave.tail_speed
        fan = (xi > wave.head_speed) & ~star
        rho[fan], u[fan], p[fan] = _fan_state(xi[fan], wave.state, wave.sound_speed, gamma)
    rho[star], u[star], p[star] = wave.rho_star, wave.u_star, wave.p_star
    return rho, u, p


# --------------------------------------------------------------------------------------------
# Full solution
# --------------------------------------------------------------------------------------------


class RiemannSolution:
    """Exact solution of the Riemann problem with ``left`` for x < x0 and ``right`` for x > x0.

    Attributes ``p_star``, ``u_star``, ``rho_star_left``, ``rho_star_right`` hold the star state
    (Toro sec. 4.2-4.3). Problems with vacuum have no star region: a vacuum initial state, or
    data that violate the pressure positivity condition (Delta u)_crit = 2(a_L + a_R)/(gamma-1)
    > u_R - u_L (Toro sec. 4.3.1), so that vacuum is generated (sec. 4.6.3, eq. 4.82). For them
    ``p_star`` is 0, ``u_star`` and the star densities are nan, and ``vacuum`` is True.
    """

    left: GasState
    right: GasState
    gamma: float
    x0: float
    vacuum: bool
    p_star: float
    u_star: float
    rho_star_left: float
    rho_star_right: float

    def __init__(self, left: GasState, right: GasState, gamma: float, x0: float = 0.0):
        if not isinstance(left, GasState) or not isinstance(right, GasState):
            raise TypeError("left and right must be GasState instances")
        if left.is_vacuum and right.is_vacuum:
            raise ValueError("left and right states are both vacuum: there is no gas")
        self.left, self.right = left, right
        self.gamma = _check_gamma(gamma)
        self.x0 = float(x0)
        if not math.isfinite(self.x0):
            raise ValueError(f"x0 must be finite, got {x0!r}")

        self.vacuum = left.is_vacuum or right.is_vacuum or _generates_vacuum(left, right, self.gamma)
        if self.vacuum:
            self._init_vacuum()
        else:
            self._init_star_region()

    def _init_star_region(self) -> None:
        """Star state from eqs. 4.5 and 4.9; both outer waves meet the contact at u*."""
        g = self.gamma
        self.p_star = _solve_star_pressure(self.left, self.right, g)
        self.u_star = _star_velocity(self.p_star, self.left, self.right, g)
        self._left_wave = _left_facing_wave(self.left, self.p_star, self.u_star, g)
        self._right_wave = _left_facing_wave(_mirror(self.right), self.p_star, -self.u_star, g)
        self.rho_star_left = self._left_wave.rho_star
        self.rho_star_right = self._right_wave.rho_star
        self._left_edge = self._right_edge = self.u_star

    def _init_vacuum(self) -> None:
        """Rarefactions into vacuum (Toro 4.6.1-4.6.3): each gas side ends at its vacuum front."""
        g = self.gamma
        self.p_star = 0.0
        self.u_star = self.rho_star_left = self.rho_star_right = math.nan
        self._left_wave = self._right_wave = None
        self._left_edge, self._right_edge = -math.inf, math.inf
        if not self.left.is_vacuum:
            front = _vacuum_front_speed(self.left, g)  # S*_L
            self._left_wave = _left_facing_wave(self.left, 0.0, front, g)
            self._left_edge = front
        if not self.right.is_vacuum:
            mirrored = _mirror(self.right)
            front = _vacuum_front_speed(mirrored, g)  # -S*_R, S*_R = u_R - 2 a_R/(gamma-1)
            self._right_wave = _left_facing_wave(mirrored, 0.0, front, g)
            self._right_edge = -front

    def sample(self, x: np.ndarray, t: float) -> dict[str, np.ndarray]:
        """Exact solution at positions x (any shape) and time t > 0 (Toro sec. 4.5).

        Returns arrays of x's shape under 'density', 'velocity', 'pressure' and
        'internal_energy' (ideal gas, e = p/((gamma-1) rho)). In vacuum density, pressure and
        internal energy are 0 and the velocity is (x - x0)/t (the speed of a test particle leaving
        the diaphragm; continuous with the adjoining fans, whose edge moves at that speed).
        """
        t = float(t)
        if not (math.isfinite(t) and t > 0.0):
            raise ValueError(f"t must be a finite number > 0, got {t!r}")
        x = np.asarray(x, dtype=float)
        xi = np.array((x - self.x0) / t, dtype=float, ndmin=1)  # 1-D view for boolean masks
        rho, u, p = np.zeros(xi.shape), xi.copy(), np.zeros(xi.shape)

        on_left = xi <= self._left_edge
        if self._left_wave is not None:
            rho[on_left], u[on_left], p[on_left] = _sample_left_facing(xi[on_left], self._left_wave, self.gamma)
        on_right = (xi > self._right_edge) & ~on_left
        if self._right_wave is not None:
            r_rho, r_u, r_p = _sample_left_facing(-xi[on_right], self._right_wave, self.gamma)
            rho[on_right], u[on_right], p[on_right] = r_rho, -r_u, r_p

        e = np.zeros(xi.shape)
        gas = rho > 0.0
        e[gas] = p[gas] / rho[gas] / (self.gamma - 1.0)
        fields = {"density": rho, "velocity": u, "pressure": p, "internal_energy": e}
        return {name: value.reshape(x.shape) for name, value in fields.items()}

    def wave_speeds(self) -> dict[str, float]:
        """Speeds (dx/dt) of the wave edges, left to right.

        Keys, as applicable: 'left_shock' or 'left_head'/'left_tail' (eqs. 4.52, 4.55),
        'contact' (u*), 'right_tail'/'right_head' or 'right_shock' (eqs. 4.59, 4.62); with vacuum
        'left_vacuum_front' (S*_L) and 'right_vacuum_front' (S*_R) instead of tails and contact.
        """
        speeds: dict[str, float] = {}
        if self._left_wave is not None:
            speeds.update(self._wave_speeds("left", self._left_wave, sign=1.0))
        if not self.vacuum:
            speeds["contact"] = self.u_star
        if self._right_wave is not None:
            right = self._wave_speeds("right", self._right_wave, sign=-1.0)
            speeds.update(reversed(list(right.items())))
        return speeds

    def _wave_speeds(self, side: str, wave: _LeftFacingWave, sign: float) -> dict[str, float]:
        if wave.is_shock:
            return {f"{side}_shock": sign * wave.shock_speed}
        tail = "vacuum_front" if self.vacuum else "tail"
        return {f"{side}_head": sign * wave.head_speed, f"{side}_{tail}": sign * wave.tail_speed}

    def __repr__(self) -> str:
        return (
            f"RiemannSolution(left={self.left}, right={self.right}, gamma={self.gamma}, "
            f"x0={self.x0}, p_star={self.p_star:.6g}, u_star={self.u_star:.6g})"
        )


def l1_errors(
    x,
    density,
    velocity,
    pressure,
    internal_energy,
    solution: RiemannSolution,
    t: float,
    window=(-0.4, 0.4),
) -> dict[str, float]:
    """Particle-mean L1 errors against the exact solution.

    Over the particles with window[0] < x_i < window[1]: mean_i |q_i - q_exact(x_i, t)| for q in
    density, velocity, pressure and internal_energy. ``x`` holds 1-D positions; the other arrays
    have its shape. Raises ValueError if no particle lies in the window.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"x must be a 1-D array of positions, got shape {x.shape}")
    arrays = (density, velocity, pressure, internal_energy)
    values = {name: np.asarray(a, dtype=float) for name, a in zip(_QUANTITIES, arrays)}
    for name, value in values.items():
        if value.shape != x.shape:
            raise ValueError(f"{name} has shape {value.shape}, expected {x.shape}")
    lo, hi = window
    inside = (x > lo) & (x < hi)
    if not inside.any():
        raise ValueError(f"no particle lies in the window {tuple(window)}")
    exact = solution.sample(x[inside], t)
    return {name: float(np.mean(np.abs(values[name][inside] - exact[name]))) for name in _QUANTITIES}
