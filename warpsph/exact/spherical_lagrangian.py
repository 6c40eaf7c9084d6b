"""1-D spherically symmetric Lagrangian hydrodynamics with self-gravity: the reference for 3-D runs
that are spherical (Evrard's collapse; a check on the Sedov blast).

The staggered mesh of von Neumann & Richtmyer (1950; Richtmyer & Morton 1967, sec. 10.4;
Bowers & Wilson 1991, ch. 4): shell interfaces (nodes) at radii r_i, i = 0..N, carry the
velocities u_i; the N shells between them carry fixed masses dm_k, density, specific internal
energy e_k and pressure p_k = (gamma - 1) rho_k e_k. With P_k = p_k + q_k, a node's acceleration is

    a_i = -4 pi r_i^2 (P_{i+1/2} - P_{i-1/2}) / m_i - G M_i / r_i^2

(m_i = (dm_{i-1/2} + dm_{i+1/2}) / 2 the node mass, M_i the mass inside r_i, a Lagrangian
constant), and one step dt is kick-drift-kick with the time-centred energy update:

    u_i^{n+1/2} = u_i^n + dt/2 a_i^n,      r_i^{n+1} = r_i^n + dt u_i^{n+1/2}
    rho_k^{n+1} = dm_k / (4 pi / 3 (r_{k+1}^3 - r_k^3))
    e_k^{n+1}   = e_k^n - ((p_k^n + p_k^{n+1}) / 2 + q_k) (1/rho_k^{n+1} - 1/rho_k^n)
    u_i^{n+1}   = u_i^{n+1/2} + dt/2 a_i^{n+1}

the energy update solved exactly for e^{n+1} (p^{n+1} is linear in it). The viscosity is
q_k = rho_k (c_q^2 du_k^2 + c_l c_k |du_k|) where du_k = u_{k+1} - u_k < 0 and the shell's volume
shrinks, else 0 (quadratic term of von Neumann & Richtmyer, linear term of Landshoff). The centre
node is fixed (u_0 = 0); outside the last shell the pressure is zero (a free surface).

The time step is the Courant limit over shells, dt = C min_k dr_k / (c_k (1 + c_l) +
2 c_q^2 |du_k| (compressing) + |du_k|), with the viscous signal speed and the shell's own rate
of change of width, and the free-fall limit C_ff sqrt(r_i / |g_i|) (``free_fall``). Everything is
vectorised over shells (numpy); Evrard's sphere on N equal-mass shells takes about 45 N steps
to t = 3 (its outer shells are thin).

Conservation: gravity derives from W = -sum_i G m_i M_i / r_i (each node's term depends on its
own r_i only, so the node accelerations are exactly -dW/dr_i / m_i). Without shocks the total
E_kin + E_th + W is conserved to the integrator's second order in dt; the viscous heating's
update is not the exact work of the viscous forces, so through shocks the total drifts at first
order (tested: 0.5 % of |W(0)| over Evrard's t <= 3 at C = 0.25, halving with C).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["SphericalLagrangian", "evrard_sphere", "uniform_sphere"]

FOUR_PI = 4.0 * math.pi


@dataclass
class SphericalLagrangian:
    """Shells of a spherically symmetric gas; ``run`` advances them and records energies.

    ``radii``: the N + 1 node radii (radii[0] = 0); ``velocities``: node velocities;
    ``shell_masses``: N shell masses; ``energy``: N specific internal energies."""

    radii: np.ndarray
    velocities: np.ndarray
    shell_masses: np.ndarray
    energy: np.ndarray
    gamma: float = 5.0 / 3.0
    G: float = 0.0
    courant: float = 0.25
    c_quadratic: float = 2.0
    c_linear: float = 0.3
    free_fall: float = 0.02
    t: float = 0.0
    history: list = field(default_factory=list)

    def __post_init__(self) -> None:
        self.radii = np.asarray(self.radii, dtype=float).copy()
        self.velocities = np.asarray(self.velocities, dtype=float).copy()
        self.shell_masses = np.asarray(self.shell_masses, dtype=float)
        self.energy = np.asarray(self.energy, dtype=float).copy()
        n = len(self.shell_masses)
        if self.radii.shape != (n + 1,) or self.velocities.shape != (n + 1,) or self.energy.shape != (n,):
            raise ValueError("SphericalLagrangian: radii and velocities need N + 1 entries, energy N (N = number of shells)")
        if self.radii[0] != 0.0 or np.any(np.diff(self.radii) <= 0.0):
            raise ValueError("SphericalLagrangian: radii must start at 0 and increase")
        # node masses (the centre node has half the first shell) and the mass inside each node
        self.node_masses = 0.5 * (np.concatenate([[0.0], self.shell_masses]) + np.concatenate([self.shell_masses, [0.0]]))
        self.enclosed = np.concatenate([[0.0], np.cumsum(self.shell_masses)])
        self.density = self._density(self.radii)
        self.pressure = (self.gamma - 1.0) * self.density * self.energy
        self.viscosity = np.zeros(n)
        self.steps = 0  # steps taken by the last run()

    # ------------------------------------------------------------------ pieces of a step

    def _density(self, radii):
        return self.shell_masses / (FOUR_PI / 3.0 * np.diff(radii**3))

    def _viscosity(self, density, velocities, sound_speed, radii):
        du = np.diff(velocities)
        # only where the shell's volume shrinks (d/dt of r^3 across it < 0) as well: a shell whose
        # outer node is slower can still expand (spherical divergence), and q would then cool it
        compress = (du < 0.0) & (np.diff(radii**2 * velocities) < 0.0)
        return np.where(compress, density * (self.c_quadratic**2 * du * du + self.c_linear * sound_speed * np.abs(du)), 0.0)

    def _acceleration(self, radii, total_pressure):
        """Node accelerations: pressure + viscosity gradient and G M_i / r_i^2 inward; 0 at the centre."""
        a = np.zeros_like(radii)
        outer = np.concatenate([total_pressure[1:], [0.0]])  # P_{i+1/2}; zero outside the surface
        inner = total_pressure
        r = radii[1:]
        a[1:] = -FOUR_PI * r * r * (outer - inner) / self.node_masses[1:]
        if self.G:
            a[1:] -= self.G * self.enclosed[1:] / (r * r)
        return a

    def _time_step(self) -> float:
        dr = np.diff(self.radii)
        c = np.sqrt(self.gamma * self.pressure / self.density)
        du = np.diff(self.velocities)
        # sound, the viscous signal of a compressed shell, and the shell's own rate of change of
        # width (an expanding surface shell has no other bound)
        signal = c + 2.0 * self.c_quadratic**2 * np.abs(np.minimum(du, 0.0)) + self.c_linear * c + np.abs(du)
        dt = self.courant * np.min(dr / np.maximum(signal, 1e-300))
        if self.G:
            g = self.G * self.enclosed[1:] / self.radii[1:] ** 2
            dt = min(dt, self.free_fall * float(np.min(np.sqrt(self.radii[1:] / g))))
        return float(dt)

    # ------------------------------------------------------------------ diagnostics

    def energies(self) -> dict:
        """Kinetic (nodes), thermal (shells), potential (W = -sum G m_i M_i / r_i) and total."""
        kinetic = 0.5 * float(np.sum(self.node_masses * self.velocities**2))
        thermal = float(np.sum(self.shell_masses * self.energy))
        potential = -self.G * float(np.sum(self.node_masses[1:] * self.enclosed[1:] / self.radii[1:])) if self.G else 0.0
        return {"time": self.t, "kinetic": kinetic, "thermal": thermal, "potential": potential, "total": kinetic + thermal + potential}

    def profiles(self) -> dict:
        """Shell-centred radius (mass-weighted cube mean), density, velocity, pressure, entropy p / rho^gamma."""
        r_mid = (0.5 * (self.radii[1:] ** 3 + self.radii[:-1] ** 3)) ** (1.0 / 3.0)
        u_mid = 0.5 * (self.velocities[1:] + self.velocities[:-1])
        return {
            "radius": r_mid,
            "density": self.density.copy(),
            "velocity": u_mid,
            "pressure": self.pressure.copy(),
            "entropy": self.pressure / self.density**self.gamma,
        }

    # ------------------------------------------------------------------ time loop

    def run(self, t_end: float, record_every: float | None = None, max_steps: int = 10_000_000) -> "SphericalLagrangian":
        """Advance to t_end (landing on it exactly), recording energies every ``record_every``."""
        if not self.history:
            self.history.append(self.energies())
        next_record = None if record_every is None else self.t + record_every
        steps = 0
        while self.t < t_end * (1.0 - 1e-14):
            dt = min(self._time_step(), t_end - self.t)
            if next_record is not None:
                dt = min(dt, next_record - self.t)
            self._step(dt)
            steps += 1
            if steps > max_steps:
                raise RuntimeError(f"SphericalLagrangian: more than {max_steps} steps before t = {t_end:g} (at t = {self.t:g})")
            if next_record is not None and self.t >= next_record * (1.0 - 1e-12):
                self.history.append(self.energies())
                next_record += record_every
        self.steps = steps
        return self

    def _step(self, dt: float) -> None:
        """Kick-drift-kick with the time-centred energy update; velocities are kept at integer
        times (half kicks on both sides), so variable dt stays second order."""
        g = self.gamma
        a = self._acceleration(self.radii, self.pressure + self.viscosity)
        u_half = self.velocities + 0.5 * dt * a
        u_half[0] = 0.0
        radii_new = self.radii + dt * u_half
        if np.any(np.diff(radii_new) <= 0.0):
            raise RuntimeError(f"SphericalLagrangian: shells crossed at t = {self.t + dt:g}; use a smaller courant")
        rho_new = self._density(radii_new)
        c = np.sqrt(g * self.pressure / self.density)
        q = self._viscosity(0.5 * (rho_new + self.density), u_half, c, 0.5 * (self.radii + radii_new))
        dvol = 1.0 / rho_new - 1.0 / self.density
        # e1 = e0 - ((p0 + (g-1) rho1 e1)/2 + q) dvol, solved for e1
        e_new = (self.energy - (0.5 * self.pressure + q) * dvol) / (1.0 + 0.5 * (g - 1.0) * rho_new * dvol)
        self.radii, self.density, self.energy, self.viscosity = radii_new, rho_new, e_new, q
        self.pressure = (g - 1.0) * rho_new * e_new
        a_new = self._acceleration(radii_new, self.pressure + q)
        self.velocities = u_half + 0.5 * dt * a_new
        self.velocities[0] = 0.0
        self.t += dt


def evrard_sphere(shells: int, mass: float = 1.0, radius: float = 1.0, G: float = 1.0, u0: float = 0.05, gamma: float = 5.0 / 3.0, **options) -> SphericalLagrangian:
    """Evrard (1988): rho = M / (2 pi R^2 r) out to R, at rest, e = u0 G M / R. M(<r) = M r^2 / R^2,
    so equal-mass shells have nodes at r_i = R sqrt(i / N)."""
    radii = radius * np.sqrt(np.arange(shells + 1) / shells)
    return SphericalLagrangian(
        radii=radii,
        velocities=np.zeros(shells + 1),
        shell_masses=np.full(shells, mass / shells),
        energy=np.full(shells, u0 * G * mass / radius),
        gamma=gamma,
        G=G,
        **options,
    )


def uniform_sphere(shells: int, radius: float, density: float = 1.0, energy=None, G: float = 0.0, gamma: float = 5.0 / 3.0, **options) -> SphericalLagrangian:
    """A uniform sphere at rest on shells of equal width; ``energy``: per-shell specific energy
    (an array of N), default 0 (cold)."""
    radii = np.linspace(0.0, radius, shells + 1)
    masses = density * FOUR_PI / 3.0 * np.diff(radii**3)
    e = np.zeros(shells) if energy is None else np.asarray(energy, dtype=float)
    return SphericalLagrangian(radii=radii, velocities=np.zeros(shells + 1), shell_masses=masses, energy=e, gamma=gamma, G=G, **options)
