"""The Sedov-Taylor point explosion in a uniform ideal gas, spherical geometry, any gamma.

Reference: J. R. Kamm & F. X. Timmes, *On efficient generation of numerically robust Sedov
solutions*, LA-UR-07-2849 (2007), the "standard" case (j = 3, uniform ambient density w = 0,
zero ambient pressure); L. I. Sedov, *Similarity and Dimensional Methods in Mechanics* (1959).

An energy E released at r = 0, t = 0 in gas of density rho0 drives a shock to

    R_s(t) = xi0 (E t^2 / rho0)^(1/5),          U = dR_s/dt = (2/5) R_s / t.

Behind it the flow is self-similar in lambda = r / R_s. Kamm & Timmes write it parametrically
in the scaled velocity V, which runs from V0 = 2 / (5 gamma) (the centre, lambda -> 0) to
V2 = 4 / (5 (gamma + 1)) (the shock, lambda = 1), through

    x1 = a V,  x2 = b (c V - 1),  x3 = d (1 - e V),  x4 = b (1 - c V / gamma)
    lambda = x1^-alpha0 x2^-alpha2 x3^-alpha1                       (K&T eq. 8)
    f = v / v2 = x1 lambda,  g = rho / rho2 = x2^alpha3 x3^alpha4 x4^alpha5,
    h = p / p2 = x1^(3 alpha0) x3^(alpha4 - 2 alpha1) x4^(1 + alpha5)   (K&T eqs. 9-11, w = 0, j = 3)

with the strong-shock (Rankine-Hugoniot) values v2 = 2U/(gamma+1), rho2 = rho0 (gamma+1)/(gamma-1),
p2 = 2 rho0 U^2/(gamma+1) just behind the shock. xi0 follows from energy conservation,
E = int_0^R_s (rho v^2/2 + p/(gamma-1)) 4 pi r^2 dr = alpha rho0 R_s^5 / t^2, xi0 = alpha^(-1/5):
0.4936 (xi0 1.15167) for gamma = 5/3, 0.8511 (xi0 1.03275) for gamma = 1.4.

The exponents are singular at gamma = 2 (alpha5 = 2/(gamma-2)) and at gamma = 7 (d's denominator
7 - gamma), Kamm & Timmes' "singular" and "vacuum" cases, which are not implemented here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad

__all__ = ["SedovSolution"]

_BISECTIONS = 100  # halvings of the ln(V - V0) bracket (about 160 wide): to 1e-28 in ln(delta)


@dataclass(frozen=True)
class _Exponents:
    a: float
    b: float
    c: float
    d: float
    e: float
    alpha0: float
    alpha1: float
    alpha2: float
    alpha3: float
    alpha4: float
    alpha5: float


def _exponents(gamma: float) -> _Exponents:
    """Kamm & Timmes (2007) eqs. (5)-(7) for j = 3, w = 0 (nu = j + 2 - w = 5)."""
    j, nu = 3.0, 5.0
    g = gamma
    alpha2 = (1.0 - g) / (2.0 * (g - 1.0) + j)
    alpha1 = nu * g / (2.0 + j * (g - 1.0)) * (2.0 * j * (2.0 - g) / (g * nu**2) - alpha2)
    return _Exponents(
        a=nu * (g + 1.0) / 4.0,
        b=(g + 1.0) / (g - 1.0),
        c=nu * g / 2.0,
        d=nu * (g + 1.0) / (nu * (g + 1.0) - 2.0 * (2.0 + j * (g - 1.0))),
        e=(2.0 + j * (g - 1.0)) / 2.0,
        alpha0=2.0 / nu,
        alpha1=alpha1,
        alpha2=alpha2,
        alpha3=j / (2.0 * (g - 1.0) + j),
        alpha4=alpha1 * nu / (2.0 - g),
        alpha5=2.0 / (g - 2.0),
    )


class SedovSolution:
    """The spherical Sedov-Taylor blast of energy ``energy`` in gas of density ``rho0``, adiabatic
    index ``gamma`` (1 < gamma < 7, gamma != 2) and zero ambient pressure."""

    def __init__(self, gamma: float, energy: float = 1.0, rho0: float = 1.0):
        gamma, energy, rho0 = float(gamma), float(energy), float(rho0)
        if not (1.0 < gamma < 7.0) or abs(gamma - 2.0) < 1e-6:
            raise ValueError(
                f"Sedov solution: gamma must lie in (1, 7) and differ from 2 (the singular case), got {gamma!r}"
            )
        if not (energy > 0.0 and rho0 > 0.0 and math.isfinite(energy) and math.isfinite(rho0)):
            raise ValueError(f"Sedov solution: energy and rho0 must be positive and finite, got {energy!r}, {rho0!r}")
        self.gamma, self.energy, self.rho0 = gamma, energy, rho0
        self._k = _exponents(gamma)
        self.v_centre = 2.0 / (5.0 * gamma)  # V0
        self.v_shock = 4.0 / (5.0 * (gamma + 1.0))  # V2
        self._delta_shock = self.v_shock - self.v_centre
        # lambda^3 ~ delta^(-3 alpha2) is below 1e-30 here for every gamma in (1, 7)
        self._log_delta_min = math.log(self._delta_shock) - 30.0 * math.log(10.0) / (-3.0 * self._k.alpha2)
        self.alpha = self._energy_integral()
        self.xi0 = self.alpha**-0.2

    # ------------------------------------------------------------------ self-similar profiles

    def _similarity(self, delta):
        """(lambda, f, g, h) at V = V0 + delta (array, 0 < delta <= V2 - V0). The offset from the
        centre's V0 is the variable so that x2 = b c delta keeps its precision where lambda -> 0
        (lambda ~ delta^-alpha2, and -alpha2 is small for gamma near 1)."""
        k = self._k
        V = self.v_centre + delta
        x1 = k.a * V
        x2 = k.b * k.c * delta  # b (c V - 1) with c V0 = 1
        x3 = k.d * (1.0 - k.e * V)
        x4 = k.b * (1.0 - k.c * V / self.gamma)
        lam = x1**-k.alpha0 * x2**-k.alpha2 * x3**-k.alpha1
        f = x1 * lam
        g = x2**k.alpha3 * x3**k.alpha4 * x4**k.alpha5
        h = x1 ** (3.0 * k.alpha0) * x3 ** (k.alpha4 - 2.0 * k.alpha1) * x4 ** (1.0 + k.alpha5)
        return lam, f, g, h

    def _dlnlambda_dlndelta(self, delta):
        """d ln(lambda) / d ln(delta), from ln lambda = -alpha0 ln x1 - alpha2 ln x2 - alpha1 ln x3."""
        k = self._k
        V = self.v_centre + delta
        return delta * (-k.alpha0 / V + k.alpha1 * k.d * k.e / (k.d * (1.0 - k.e * V))) - k.alpha2

    def _energy_integral(self) -> float:
        """alpha = E t^2 / (rho0 R_s^5) = (32 pi / 25) / (gamma^2 - 1) int_0^1 (g f^2 + h) lambda^2 dlambda.

        From E = 4 pi R_s^3 int (rho2 g (v2 f)^2 / 2 + p2 h / (gamma - 1)) lambda^2 dlambda with
        the post-shock values above and U = (2/5) R_s / t. Integrated over y = ln(delta)
        (lambda^2 dlambda = lambda^3 dln(lambda)/dy dy): the integrand falls as
        exp(-3 alpha2 y) towards the centre, and the part below delta_min is below 1e-30."""
        gam = self.gamma

        def integrand(y):
            delta = math.exp(y)
            lam, f, g, h = self._similarity(delta)
            return (g * f * f + h) * lam**3 * self._dlnlambda_dlndelta(delta)

        value, _ = quad(
            integrand, self._log_delta_min, math.log(self._delta_shock), epsabs=0.0, epsrel=1e-10, limit=400
        )
        return 32.0 * math.pi / 25.0 / (gam * gam - 1.0) * value

    # ------------------------------------------------------------------ physical profiles

    def shock_radius(self, t: float) -> float:
        """R_s = xi0 (E t^2 / rho0)^(1/5)."""
        return self.xi0 * (self.energy * t * t / self.rho0) ** 0.2

    def post_shock(self, t: float) -> tuple[float, float, float]:
        """(rho2, v2, p2) immediately behind the shock at time t (strong-shock jump conditions)."""
        U = 0.4 * self.shock_radius(t) / t
        g = self.gamma
        return self.rho0 * (g + 1.0) / (g - 1.0), 2.0 * U / (g + 1.0), 2.0 * self.rho0 * U * U / (g + 1.0)

    def _delta_of_lambda(self, lam):
        """delta = V - V0 with lambda(V) = lam, by vectorised bisection in ln(delta) (lambda rises
        monotonically with V)."""
        lo = np.full(lam.shape, self._log_delta_min)
        hi = np.full(lam.shape, math.log(self._delta_shock))
        target = np.log(lam)
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            below = np.log(self._similarity(np.exp(mid))[0]) < target
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        return np.exp(0.5 * (lo + hi))

    def profiles(self, r, t: float) -> dict:
        """density, radial velocity and pressure at radii ``r`` (array) and time t > 0; outside the
        shock the undisturbed gas (rho0, 0, 0)."""
        if not t > 0.0:
            raise ValueError(f"Sedov solution: t must be > 0, got {t!r}")
        r = np.abs(np.asarray(r, dtype=float))
        R = self.shock_radius(t)
        rho2, v2, p2 = self.post_shock(t)
        rho = np.full(r.shape, self.rho0)
        v = np.zeros(r.shape)
        p = np.zeros(r.shape)
        inside = (r < R) & (r > 0.0)
        if inside.any():
            _, f, g, h = self._similarity(self._delta_of_lambda(r[inside] / R))
            rho[inside], v[inside], p[inside] = rho2 * g, v2 * f, p2 * h
        centre = r == 0.0
        rho[centre], v[centre] = 0.0, 0.0
        # the centre's pressure is the limit of h as lambda -> 0 (finite: h does not involve x2)
        if centre.any():
            p[centre] = p2 * self._similarity(np.array([0.0]))[3][0]
        return {"density": rho, "velocity": v, "pressure": p}
