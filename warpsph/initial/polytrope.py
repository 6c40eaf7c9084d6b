"""Polytropic gas spheres: Lane–Emden solution, stellar structure and particle placement.

A polytrope (Chandrasekhar 1939, *An Introduction to the Study of Stellar Structure*, ch. IV;
docs/physics.md, "Polytropes") is a self-gravitating sphere in hydrostatic equilibrium with

    p = K ρ^(1 + 1/n)                                                       (polytropic law)

Writing ρ = ρ_c θⁿ and r = a ξ with

    a² = (n + 1) K ρ_c^(1/n − 1) / (4πG)                                    (length scale)

turns hydrostatic equilibrium dp/dr = −G M(r) ρ / r² plus dM/dr = 4π r² ρ into the Lane–Emden
equation

    (1/ξ²) d/dξ (ξ² dθ/dξ) = −θⁿ,   θ(0) = 1,  θ'(0) = 0                   (Lane–Emden)

whose first zero ξ₁ is the surface, R = a ξ₁. Integrating the equation once gives the mass

    M(r) = 4π a³ ρ_c (−ξ² θ'(ξ)),   M = 4π a³ ρ_c (−ξ₁² θ'(ξ₁))             (mass)

and the virial theorem gives the gravitational energy (Chandrasekhar 1939, ch. IV)

    E_grav = −3/(5 − n) · G M² / R.                                         (energy)

An ideal gas on an isentrope with adiabatic index γ has n = 1/(γ − 1) (n = 2.5 for γ = 1.4).
Finite solutions exist for 0 ≤ n < 5; n = 5 reaches θ = 0 only at ξ → ∞.

Units: any consistent set (SI or the code's internal units); lengths, masses, densities,
pressures and G are returned in the units they were given in. Only numpy is used.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Polytrope",
    "lane_emden",
    "build_polytrope",
    "place_particles",
]

#: Largest ξ the integrator walks to before giving up (n very close to 5): the surface ξ₁ grows
#: without bound as n -> 5 (ξ₁ = 31.8 at n = 4.5, 171 at n = 4.9, about 5 s of RK4 steps at
#: dxi = 1e-4); beyond this the solution is refused rather than integrated for minutes.
_XI_MAX = 200.0


def _check_index(n: float) -> float:
    try:
        n = float(n)
    except (TypeError, ValueError):
        raise ValueError(f"polytropic index n must be a number, got {n!r}") from None
    if not math.isfinite(n) or n < 0.0 or n >= 5.0:
        raise ValueError(f"polytropic index n = {n!r} is not allowed: need 0 <= n < 5 (n >= 5 has no finite surface)")
    return n


def _theta_pow(theta: float, n: float) -> float:
    """θⁿ with θ clipped at 0 (the surface); 0⁰ = 1 so n = 0 stays a uniform sphere."""
    return (theta if theta > 0.0 else 0.0) ** n


def _rk4_step(xi: float, th: float, ph: float, h: float, n: float) -> tuple[float, float]:
    """One classical RK4 step of (θ, φ = θ') with θ' = φ, φ' = −θⁿ − 2φ/ξ (requires ξ > 0)."""
    k1t = ph
    k1p = -_theta_pow(th, n) - 2.0 * ph / xi
    x2 = xi + 0.5 * h
    t2 = th + 0.5 * h * k1t
    p2 = ph + 0.5 * h * k1p
    k2t = p2
    k2p = -_theta_pow(t2, n) - 2.0 * p2 / x2
    t3 = th + 0.5 * h * k2t
    p3 = ph + 0.5 * h * k2p
    k3t = p3
    k3p = -_theta_pow(t3, n) - 2.0 * p3 / x2
    x4 = xi + h
    t4 = th + h * k3t
    p4 = ph + h * k3p
    k4t = p4
    k4p = -_theta_pow(t4, n) - 2.0 * p4 / x4
    return (
        th + h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t),
        ph + h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p),
    )


def _hermite_root(h: float, t0: float, d0: float, t1: float, d1: float) -> float:
    """Root s in [0, h] of the cubic Hermite interpolant through (0, t0, d0), (h, t1, d1); t0 > 0 >= t1."""
    lo, hi = 0.0, h
    for _ in range(60):
        s = 0.5 * (lo + hi)
        u = s / h
        h00 = (1 + 2 * u) * (1 - u) ** 2
        h10 = u * (1 - u) ** 2
        h01 = u * u * (3 - 2 * u)
        h11 = u * u * (u - 1)
        val = h00 * t0 + h10 * h * d0 + h01 * t1 + h11 * h * d1
        if val > 0.0:
            lo = s
        else:
            hi = s
    return 0.5 * (lo + hi)


#: Near the surface, RK4 steps are shortened to _GRADE × (estimated distance to the zero).
_GRADE = 0.01


@functools.lru_cache(maxsize=32)
def _lane_emden_cached(n: float, dxi: float):
    # Series start about the centre (Chandrasekhar 1939, ch. IV):
    # θ = 1 − ξ²/6 + n ξ⁴/120 − n(8n − 5) ξ⁶/15120 + …
    c6 = n * (8.0 * n - 5.0) / 15120.0
    x = dxi
    th = 1.0 - x * x / 6.0 + n * x**4 / 120.0 - c6 * x**6
    ph = -x / 3.0 + n * x**3 / 30.0 - 6.0 * c6 * x**5
    xs = [0.0, x]
    ts = [1.0, th]
    ps = [0.0, ph]
    k = 1  # index of the grid node at (or last passed by) x
    while True:
        # Distance to the surface by linear extrapolation, t ≈ θ/(−θ'). Within ~dxi/_GRADE of it,
        # θⁿ (n not an integer) loses smoothness, so steps shrink to _GRADE·t: the error of
        # θ'(ξ₁) then stays at the RK4 level instead of degrading to ~dxi^(n+1).
        t_est = th / -ph if ph < 0.0 else math.inf
        x_node = (k + 1) * dxi  # ξ_k = k·dxi exactly (no accumulated drift)
        if x_node > _XI_MAX:
            raise ValueError(
                f"the Lane–Emden solution for n = {n!r} has no surface below xi = {_XI_MAX:g} "
                "(it moves out without bound as n -> 5); use n <= 4.9"
            )
        h = x_node - x
        if _GRADE * t_est < h:
            h = _GRADE * t_est
            if t_est < 1e-13 * x:
                h = 2.0 * t_est  # close enough: overshoot to bracket the zero
        tn, pn = _rk4_step(x, th, ph, h, n)
        if tn <= 0.0:
            break
        x, th, ph = x + h, tn, pn
        if x >= x_node * (1.0 - 1e-15):
            x = x_node
            k += 1
            xs.append(x)
            ts.append(th)
            ps.append(ph)
    # First zero inside (x, x + h]: cubic Hermite root as a first guess, then Newton on the RK4 step
    # length s from the last positive state, θ_RK4(x + s) = 0 with dθ/ds = φ.
    s = _hermite_root(h, th, ph, tn, pn)
    for _ in range(8):
        ts_, ps_ = _rk4_step(x, th, ph, s, n)
        if ps_ >= 0.0:
            break
        s_new = min(max(s - ts_ / ps_, 0.0), h)
        done = abs(s_new - s) <= 1e-15 * (x + s)
        s = s_new
        if done:
            break
    _, p_end = _rk4_step(x, th, ph, s, n)
    xi1 = x + s
    if xi1 - xs[-1] <= 1e-9 * dxi:
        # The zero (nearly) coincides with the last grid node: the surface replaces that node.
        xs.pop()
        ts.pop()
        ps.pop()
    xs.append(xi1)
    ts.append(0.0)
    ps.append(p_end)
    xi_arr = np.asarray(xs, dtype=np.float64)
    th_arr = np.asarray(ts, dtype=np.float64)
    ph_arr = np.asarray(ps, dtype=np.float64)
    for arr in (xi_arr, th_arr, ph_arr):
        arr.setflags(write=False)
    return xi_arr, th_arr, ph_arr, float(xi1)


def lane_emden(n: float, dxi: float = 1e-4) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Solve the Lane–Emden equation θ'' + (2/ξ) θ' + θⁿ = 0, θ(0) = 1, θ'(0) = 0, up to ξ₁.

    Method: the series θ ≈ 1 − ξ²/6 + nξ⁴/120 − n(8n−5)ξ⁶/15120 (Chandrasekhar 1939, ch. IV)
    gives the state at ξ = dxi, which avoids the 2θ'/ξ singularity at the centre; classical
    RK4 with fixed step ``dxi`` then integrates (θ, θ') until θ changes sign. Within ~100·dxi of
    the surface, where θⁿ stops being smooth for non-integer n, the steps shrink to 1 % of the
    estimated distance θ/(−θ') to the zero (still landing on every grid node), so θ'(ξ₁) keeps the
    RK4 accuracy instead of an error ~dxi^(n+1). The first zero ξ₁ is located by the cubic Hermite
    interpolant of the crossing step and refined by Newton's method on the length of a final RK4
    step. Accuracy at dxi = 1e-4: ξ₁ and −ξ₁²θ'(ξ₁) to ~1e-14 relative for 0 <= n <= 4 (ξ₁ = π for
    n = 1 to 1e-15).

    Parameters
    ----------
    n : polytropic index, 0 <= n < 5 (dimensionless). n >= 5 raises ``ValueError``.
    dxi : step in ξ (dimensionless), 0 < dxi <= 0.01.

    Returns
    -------
    xi : (K,) array, ξ_k = k·dxi for k < K−1 and the last entry ξ₁ (so xi[0] = 0, xi[-1] = ξ₁).
    theta : (K,) array, θ(ξ_k); theta[0] = 1 and theta[-1] = 0 exactly.
    dtheta : (K,) array, dθ/dξ at ξ_k; dtheta[0] = 0 and dtheta[-1] = θ'(ξ₁) < 0.
    xi1 : float, the first zero ξ₁.

    The arrays are read-only and cached per (n, dxi). Cost is ~ξ₁/dxi RK4 steps (ξ₁ = π for n = 1,
    5.355 for n = 2.5, 31.8 for n = 4.5, growing without bound as n → 5).
    """
    n = _check_index(n)
    try:
        dxi = float(dxi)
    except (TypeError, ValueError):
        raise ValueError(f"step dxi must be a number, got {dxi!r}") from None
    if not math.isfinite(dxi) or not (0.0 < dxi <= 0.01):
        raise ValueError(f"step dxi = {dxi!r} is not allowed: need 0 < dxi <= 0.01")
    return _lane_emden_cached(n, dxi)


def _hermite_eval(x, xs, ys, dys, idx):
    """Cubic Hermite interpolation on interval [xs[idx], xs[idx+1]] (vectorised)."""
    x0 = xs[idx]
    h = xs[idx + 1] - x0
    u = (x - x0) / h
    u2 = u * u
    h00 = (1 + 2 * u) * (1 - u) ** 2
    h10 = u * (1 - u) ** 2
    h01 = u2 * (3 - 2 * u)
    h11 = u2 * (u - 1)
    return h00 * ys[idx] + h10 * h * dys[idx] + h01 * ys[idx + 1] + h11 * h * dys[idx + 1]


@dataclass(frozen=True, eq=False)
class Polytrope:
    """A polytropic sphere of index n, mass M and radius R in equilibrium under gravity G.

    Attributes (units: those of ``mass``, ``radius`` and ``G``)
    ----------------------------------------------------------
    n : polytropic index (p = K ρ^(1+1/n)); dimensionless.
    mass : total mass M.
    radius : surface radius R = a ξ₁.
    G : gravitational constant.
    xi, theta, dtheta : the Lane–Emden tabulation from ξ = 0 to ξ₁ (see :func:`lane_emden`).
    xi1 : first zero ξ₁.
    rho_c : central density ρ_c = M / (4π a³ (−ξ₁² θ'(ξ₁))).
    K : polytropic constant, p = K ρ^(1+1/n). For n = 0 (incompressible) K is undefined and
        stored as NaN; the pressure still follows from :attr:`central_pressure`.
    a : length scale a = R / ξ₁, with a² = (n+1) K ρ_c^(1/n−1) / (4πG).

    Profiles (density, pressure, enclosed mass) come from cubic Hermite interpolation of the table,
    exact to ~1e-12 relative for the default step; outside R the density and pressure are 0 and
    the enclosed mass is M.
    """

    n: float
    mass: float
    radius: float
    G: float
    xi: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    xi1: float
    rho_c: float
    K: float
    a: float

    # --- derived constants -------------------------------------------------------------------

    @property
    def omega(self) -> float:
        """ω = −ξ₁² θ'(ξ₁), so that M = 4π a³ ρ_c ω (dimensionless)."""
        return float(-(self.xi1**2) * self.dtheta[-1])

    @property
    def mean_density(self) -> float:
        """ρ̄ = 3M / (4π R³); ρ_c/ρ̄ = ξ₁³ / (3ω)."""
        return 3.0 * self.mass / (4.0 * math.pi * self.radius**3)

    @property
    def central_pressure(self) -> float:
        """p_c = K ρ_c^(1+1/n) = 4πG a² ρ_c² / (n+1) (also valid for n = 0)."""
        return 4.0 * math.pi * self.G * self.a**2 * self.rho_c**2 / (self.n + 1.0)

    @property
    def dynamical_time(self) -> float:
        """t_dyn = sqrt(R³ / (G M)) (docs/physics.md)."""
        return math.sqrt(self.radius**3 / (self.G * self.mass))

    # --- profiles -----------------------------------------------------------------------------

    def _locate(self, r):
        r = np.asarray(r, dtype=np.float64)
        if np.any(~np.isfinite(r)) or np.any(r < 0):
            raise ValueError("radius r must be finite and >= 0")
        xi = r / self.a
        inside = xi < self.xi1
        xi_in = np.where(inside, xi, 0.0)
        idx = np.clip(np.searchsorted(self.xi, xi_in, side="right") - 1, 0, self.xi.size - 2)
        return r, xi_in, inside, idx

    def _theta(self, xi_in, idx):
        th = _hermite_eval(xi_in, self.xi, self.theta, self.dtheta, idx)
        return np.maximum(th, 0.0)

    def density(self, r) -> np.ndarray:
        """ρ(r) = ρ_c θ(r/a)ⁿ for r < R, 0 outside (units of mass/length³)."""
        _, xi_in, inside, idx = self._locate(r)
        th = self._theta(xi_in, idx)
        return np.where(inside, self.rho_c * th**self.n, 0.0)

    def pressure(self, r) -> np.ndarray:
        """p(r) = K ρ^(1+1/n) = p_c θ(r/a)^(n+1) for r < R, 0 outside."""
        _, xi_in, inside, idx = self._locate(r)
        th = self._theta(xi_in, idx)
        return np.where(inside, self.central_pressure * th ** (self.n + 1.0), 0.0)

    def _mu(self, xi_in, idx):
        """μ(ξ) = −ξ² θ'(ξ), Hermite-interpolated with dμ/dξ = ξ² θⁿ (Lane–Emden)."""
        mu_tab, dmu_tab = self._mu_table()
        return _hermite_eval(xi_in, self.xi, mu_tab, dmu_tab, idx)

    def _mu_table(self):
        cache = self.__dict__.get("_mu_cache")
        if cache is None:
            mu = -(self.xi**2) * self.dtheta
            dmu = self.xi**2 * np.maximum(self.theta, 0.0) ** self.n
            cache = (mu, dmu)
            object.__setattr__(self, "_mu_cache", cache)
        return cache

    def enclosed_mass(self, r) -> np.ndarray:
        """M(r) = 4π a³ ρ_c (−ξ² θ'(ξ)) at ξ = r/a, M for r >= R (units of mass)."""
        _, xi_in, inside, idx = self._locate(r)
        frac = self._mu(xi_in, idx) / self.omega
        return np.where(inside, self.mass * np.clip(frac, 0.0, 1.0), self.mass)

    def radius_of_mass_fraction(self, q) -> np.ndarray:
        """Radius r with M(r) = q M, for 0 <= q <= 1 (units of length); r(0) = 0, r(1) = R.

        The tabulated M(ξ_k) brackets the root; bisection on the Hermite interpolant of
        μ = −ξ²θ' inside the bracket makes it exact to rounding.
        """
        q = np.asarray(q, dtype=np.float64)
        if np.any(~np.isfinite(q)) or np.any(q < 0) or np.any(q > 1):
            raise ValueError("mass fraction q must lie in [0, 1]")
        mu_tab, _ = self._mu_table()
        target = q * self.omega
        idx = np.clip(np.searchsorted(mu_tab, target, side="right") - 1, 0, self.xi.size - 2)
        lo = np.asarray(self.xi[idx], dtype=np.float64)
        hi = np.asarray(self.xi[idx + 1], dtype=np.float64)
        for _ in range(48):
            mid = 0.5 * (lo + hi)
            below = self._mu(mid, idx) < target
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        xi = 0.5 * (lo + hi)
        xi = np.where(q <= 0.0, 0.0, np.where(q >= 1.0, self.xi1, xi))
        return xi * self.a

    def gravitational_energy(self) -> float:
        """E_grav = −∫ G M(r)/r dm = −3/(5−n) · G M²/R (Chandrasekhar 1939, ch. IV)."""
        return -3.0 / (5.0 - self.n) * self.G * self.mass**2 / self.radius


def build_polytrope(n: float, mass: float, radius: float, G: float, dxi: float = 1e-4) -> Polytrope:
    """Polytrope of index n with total mass ``mass`` and surface radius ``radius`` under ``G``.

    From the Lane–Emden solution: a = R/ξ₁, ρ_c = M/(4π a³ ω) with ω = −ξ₁²θ'(ξ₁), and
    K = 4πG a² ρ_c^(1−1/n)/(n+1) (the length-scale relation solved for K; NaN for n = 0).
    Raises ``ValueError`` for n outside [0, 5) or non-positive/non-finite mass, radius or G.
    """
    n = _check_index(n)
    vals = {}
    for name, v in (("mass", mass), ("radius", radius), ("G", G)):
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number, got {v!r}") from None
        if not math.isfinite(fv) or fv <= 0.0:
            raise ValueError(f"{name} = {v!r} is not allowed: need a finite value > 0")
        vals[name] = fv
    xi, theta, dtheta, xi1 = lane_emden(n, dxi)
    M, R, g = vals["mass"], vals["radius"], vals["G"]
    a = R / xi1
    omega = -(xi1**2) * float(dtheta[-1])
    rho_c = M / (4.0 * math.pi * a**3 * omega)
    K = 4.0 * math.pi * g * a**2 * rho_c ** (1.0 - 1.0 / n) / (n + 1.0) if n > 0 else math.nan
    return Polytrope(
        n=n,
        mass=M,
        radius=R,
        G=g,
        xi=xi,
        theta=theta,
        dtheta=dtheta,
        xi1=xi1,
        rho_c=rho_c,
        K=K,
        a=a,
    )


# --- particle placement ---------------------------------------------------------------------


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Uniformly distributed rotation matrix (unit quaternion from four normal deviates)."""
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _close_packed_half_ball(pairs: int, rng: np.random.Generator) -> np.ndarray:
    """The ``pairs`` points nearest to the origin of a shifted fcc lattice in the half-space z > 0.

    The lattice is built from close-packed (111) layers in lattice units (nearest-neighbour
    distance 1): a triangular lattice with basis a₁ = (1, 0), a₂ = (½, √3/2) in each layer, layers
    at z = (l + ½)·√(2/3), l = 0, 1, …, layer l shifted in plane by (l mod 3)·(a₁ + a₂)/3 (ABC
    stacking: face-centred cubic / cubic close packing, one point per 1/√2 volume) and all layers
    by one random in-plane offset. The origin lies midway between two layers; the point reflection
    x → −x of the half-ball is the same fcc lattice (same ABC orientation) below z = 0, slipped in
    plane by a generic amount: close packing on both sides and a stacking fault at z = 0, across
    which neighbours are at distance >= √(2/3) (layer spacing). The random in-plane offset leaves
    no two points of the half-ball at exactly the same radius.
    Returns float64 (pairs, 3), sorted by radius.
    """
    if pairs == 0:
        return np.zeros((0, 3))
    s3 = math.sqrt(3.0)
    hz = math.sqrt(2.0 / 3.0)
    offset = rng.uniform(0.0, 1.0, size=2)
    rad = (3.0 * (2.0 * pairs) / math.sqrt(2.0) / (4.0 * math.pi)) ** (1.0 / 3.0) + 2.0
    while True:
        # Rhombus |i|, |j| <= m has inradius m·√3/2 >= rad + 3.4, more than the largest in-plane
        # shift (< 2.9), so it holds every point of the disk of radius rad.
        m = int(math.ceil(rad * 2.0 / s3)) + 4
        g = np.arange(-m, m + 1, dtype=np.float64)
        i, j = np.meshgrid(g, g, indexing="ij")
        i, j = i.ravel(), j.ravel()
        layers = []
        for l in range(int(rad / hz) + 1):
            u = i + (l % 3) / 3.0 + offset[0]
            v = j + (l % 3) / 3.0 + offset[1]
            x = u + 0.5 * v
            y = (s3 / 2.0) * v
            z = np.full_like(x, (l + 0.5) * hz)
            layers.append(np.stack([x, y, z], axis=1))
        pts = np.concatenate(layers, axis=0)
        r2 = np.einsum("ij,ij->i", pts, pts)
        inside = r2 <= rad * rad
        if np.count_nonzero(inside) >= pairs:
            break
        rad *= 1.25
    pts, r2 = pts[inside], r2[inside]
    if pairs < r2.size:
        part = np.argpartition(r2, pairs - 1)[:pairs]
        pts, r2 = pts[part], r2[part]
    return pts[np.argsort(r2, kind="stable")]


def place_particles(poly: Polytrope, count: int, seed: int = 0) -> np.ndarray:
    """Positions (count, 3) of equal-mass particles (m = M/count each) that sample ``poly``.

    Construction (a radially stretched close-packed lattice):

    1. Uniform ball: an fcc (cubic close-packed) lattice with a random in-plane offset (see
       ``_close_packed_half_ball``); the ⌊count/2⌋ points nearest to the origin with z > 0 and
       their point reflections −x, plus a particle at the origin when ``count`` is odd. The set is
       symmetric under x → −x, so the centre of mass is zero to rounding. It is then turned by a
       random rotation. ``seed`` draws the offset and the rotation (same seed, same positions).
    2. Radial map, keeping each direction: the ± pairs, sorted by lattice radius r₀, fill mass bins
       of 2m in order from the centre (after the centre particle's bin m, if any); each pair goes
       to the radius r whose enclosed mass is its bin's mid-point,

           M_poly(r) / M = F₀(r₀) = (c + 1) / count,  c = particles with smaller r₀,

       i.e. the uniform-ball enclosed fraction (r₀/R₀)³ of a continuum ball replaced by the
       discrete ball's own enclosed count at r₀. The two differ only by the lattice-sphere
       boundary noise (a small fraction of a spacing in r₀); using the count removes that noise
       and keeps every particle strictly inside R (the outermost pair sits at F₀ = 1 − 1/count).

    Consequences (verified by the tests): the particles' enclosed mass m·#{rᵢ <= r} is a staircase
    of steps 2m centred on M(r), so it differs from M(r) by at most m = M/count at every r; the
    centre of mass is zero to rounding. Near the centre neighbours sit at the fcc spacing,
    1.12·(m/ρ)^(1/3) (across the plane z = 0 where the two halves meet, >= 0.82 of that; around
    the centre particle of an odd count, ~0.7 of it, set by its neighbours' mass bin). Further
    out the radial map stretches the lattice radially by ρ̄(<r)/ρ(r) relative to tangentially
    (ρ̄(<r) = mean density inside r), so in the low-density envelope of a centrally condensed
    polytrope (n = 2.5) particles sit closer tangentially (down to ~0.2 (m/ρ)^(1/3) in the
    outermost ~2 % of the mass): the usual cost of a radial map, which relaxation removes.
    Cost: ~0.2 s for count = 1e5.

    Units: those of ``poly`` (positions in the units of ``poly.radius``).
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ValueError(f"particle count must be an integer >= 1, got {count!r}")
    count = int(count)
    rng = np.random.default_rng(seed)
    pairs = count // 2
    centre = count % 2
    half = _close_packed_half_ball(pairs, rng)
    rot = _random_rotation(rng)
    unit = (half / np.linalg.norm(half, axis=1)[:, None]) @ rot.T if pairs else half
    q = (centre + 2.0 * np.arange(pairs, dtype=np.float64) + 1.0) / count
    r = poly.radius_of_mass_fraction(q)
    upper = unit * r[:, None]
    pos = np.stack([upper, -upper], axis=1).reshape(-1, 3)  # each pair adjacent, inner first
    if centre:
        pos = np.concatenate([np.zeros((1, 3)), pos], axis=0)
    return pos
