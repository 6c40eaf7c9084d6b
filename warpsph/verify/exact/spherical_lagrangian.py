"""1-D spherically symmetric Lagrangian hydrodynamics with self-gravity: the reference for 3-D runs
that are spherical (Evrard's collapse; a check on the Sedov blast).

The staggered mesh of von Neumann & Richtmyer (1950; Richtmyer & Morton 1967, sec. 10.4;
Bowers & Wilson 1991, ch. 4): shell interfaces (nodes) at radii r_i, i = 0..N, carry the
velocities u_i; the N shells between them carry fixed masses dm_k, density, specific internal
energy e_k and pressure p_k = (gamma - 1) rho_k e_k. With P_k = p_k + q_k, a node's acceleration is

    a_i = -4 pi r_i^2 (P_{i+1/2} - P_{i-1/2}) / m_i - G M_i / r_i^2

(m_i = (dm_{i-1/2} + dm_{i+1/2}) / 2 the node mass, M_i the mass inside r_i, a Lagrangian
constant), and one step dt is kick-drift-kick with the compatible energy update of Caramana,
Burton, Shashkov & Whalen (1998, J. Comput. Phys. 146, 227):

    u_i^{n+1/2} = u_i^n + dt/2 a_i(P^n),     r_i^{n+1} = r_i^n + dt u_i^{n+1/2}
    rho_k^{n+1} = dm_k / (4 pi / 3 (r_{k+1}^3 - r_k^3))
    dm_k (e_k^{n+1} - e_k^n) = -dt/2 sum_{s = n, n+1} P_k^s (A_{k+1}^s ub_{k+1} - A_k^s ub_k)
    u_i^{n+1}   = u_i^{n+1/2} + dt/2 a_i(P^{n+1})

with A = 4 pi r^2 and ub = (u^n + u^{n+1}) / 2: each shell loses exactly the work its pressure
forces of both half kicks do on its two nodes, so the hydrodynamic part conserves
E_kin + E_th to round-off, through shocks as well. u^{n+1} depends on P^{n+1} and e^{n+1} on
u^{n+1}: the two are iterated to a fixed point (each pass shrinks the change by about C^2), with
e^{n+1} solved exactly in each pass (P^{n+1} is linear in it). The viscosity is
q_k = rho_k (c_q^2 du_k^2 + c_l c_k |du_k|) where du_k = u_{k+1} - u_k < 0 and the shell's volume
shrinks, else 0 (quadratic term of von Neumann & Richtmyer, linear term of Landshoff), from the
half-step velocities, with c_q = 1 (a shock spreads over about 3 shells; c_q = 2 spreads it over
twice as many and doubles the first-order error of Evrard's energies at a given shell count) and
c_l = 0.3. The centre node is fixed (u_0 = 0); outside the last shell the pressure is zero (a free
surface).

The time step is the Courant limit over shells, dt = C min_k dr_k / (c_k (1 + c_l) +
2 c_q^2 |du_k| (compressing) + |du_k|), with the viscous signal speed and the shell's own rate
of change of width, and the free-fall limit C_ff sqrt(r_i / |g_i|) (``free_fall``). Everything is
vectorised over shells (numpy); Evrard's sphere on N equal-mass shells takes about 27 N steps
to t = 3 (its outer shells are thin, its core dense).

Conservation: gravity derives from W = -sum_i G m_i M_i / r_i (each node's term depends on its
own r_i only, so the node accelerations are exactly -dW/dr_i / m_i); its kicks are the plain
leapfrog's, so E_kin + E_th + W is conserved to second order in dt (tested: 3e-5 of |W(0)| over
Evrard's t <= 3 on 60 shells at C = 0.25). Shocks are captured at first order: Evrard's energies
converge as 1/N (docs/verification-3d.md, benchmarks/evrard_reference.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["SphericalLagrangian", "evrard_sphere", "uniform_sphere"]

FOUR_PI = 4.0 * math.pi
#: fixed-point iterations of the compatible energy update, and the relative change of the node
#: velocities at which they stop (each iteration shrinks the change by about C^2)
COMPATIBLE_ITERATIONS = 12
COMPATIBLE_TOLERANCE = 1e-11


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
    c_quadratic: float = 1.0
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
            raise ValueError(
                "SphericalLagrangian: radii and velocities need N + 1 entries, energy N (N = number of shells)"
            )
        if self.radii[0] != 0.0 or np.any(np.diff(self.radii) <= 0.0):
            raise ValueError("SphericalLagrangian: radii must start at 0 and increase")
        # node masses (the centre node has half the first shell) and the mass inside each node
        self.node_masses = 0.5 * (
            np.concatenate([[0.0], self.shell_masses]) + np.concatenate([self.shell_masses, [0.0]])
        )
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
        return np.where(
            compress, density * (self.c_quadratic**2 * du * du + self.c_linear * sound_speed * np.abs(du)), 0.0
        )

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
        potential = (
            -self.G * float(np.sum(self.node_masses[1:] * self.enclosed[1:] / self.radii[1:])) if self.G else 0.0
        )
        return {
            "time": self.t,
            "kinetic": kinetic,
            "thermal": thermal,
            "potential": potential,
            "total": kinetic + thermal + potential,
        }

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

    def run(
        self, t_end: float, record_every: float | None = None, max_steps: int = 10_000_000
    ) -> "SphericalLagrangian":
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
                raise RuntimeError(
                    f"SphericalLagrangian: more than {max_steps} steps before t = {t_end:g} (at t = {self.t:g})"
                )
            if next_record is not None and self.t >= next_record * (1.0 - 1e-12):
                self.history.append(self.energies())
                next_record += record_every
        self.steps = steps
        return self

    def _step(self, dt: float) -> None:
        """Kick-drift-kick with the compatible energy update (module docstring): the half kicks
        use the total pressures P^n and P^{n+1}, the shells' energies change by the work those
        same forces do with the step-mean node velocities, and the two are made consistent by
        fixed-point iteration on u^{n+1}."""
        g = self.gamma
        pressure_old = self.pressure + self.viscosity  # P^n (q from the step that ended at t^n)
        area_old = FOUR_PI * self.radii**2
        a_old = self._acceleration(self.radii, pressure_old)
        u_half = self.velocities + 0.5 * dt * a_old
        u_half[0] = 0.0
        radii_new = self.radii + dt * u_half
        if np.any(np.diff(radii_new) <= 0.0):
            raise RuntimeError(f"SphericalLagrangian: shells crossed at t = {self.t + dt:g}; use a smaller courant")
        rho_new = self._density(radii_new)
        c = np.sqrt(g * self.pressure / self.density)
        q = self._viscosity(0.5 * (rho_new + self.density), u_half, c, 0.5 * (self.radii + radii_new))
        area_new = FOUR_PI * radii_new**2
        mass_energy = self.shell_masses * self.energy
        u_new = u_half + 0.5 * dt * a_old  # first guess: the forces do not change over the step
        for _ in range(COMPATIBLE_ITERATIONS):
            u_mean = 0.5 * (self.velocities + u_new)
            # work rates per shell: sum over its two nodes of (outer - inner) A u_mean
            rate_old = np.diff(area_old * u_mean)
            rate_new = np.diff(area_new * u_mean)
            # dm (e1 - e0) = -dt/2 (P^n rate_old + ((g-1) rho1 e1 + q) rate_new), solved for e1
            e_new = (mass_energy - 0.5 * dt * (pressure_old * rate_old + q * rate_new)) / (
                self.shell_masses + 0.5 * dt * (g - 1.0) * rho_new * rate_new
            )
            a_new = self._acceleration(radii_new, (g - 1.0) * rho_new * e_new + q)
            u_next = u_half + 0.5 * dt * a_new
            u_next[0] = 0.0
            change = float(np.max(np.abs(u_next - u_new)))
            u_new = u_next
            if change <= COMPATIBLE_TOLERANCE * float(np.max(np.abs(u_new))):
                break
        else:
            raise RuntimeError(
                f"SphericalLagrangian: the energy update did not converge at t = {self.t + dt:g}; use a smaller courant"
            )
        if np.any(e_new < 0.0):
            raise RuntimeError(
                f"SphericalLagrangian: negative internal energy at t = {self.t + dt:g}; use a smaller courant"
            )
        self.radii, self.density, self.energy, self.viscosity = radii_new, rho_new, e_new, q
        self.pressure = (g - 1.0) * rho_new * e_new
        self.velocities = u_new
        self.t += dt


def evrard_sphere(
    shells: int,
    mass: float = 1.0,
    radius: float = 1.0,
    G: float = 1.0,
    u0: float = 0.05,
    gamma: float = 5.0 / 3.0,
    spacing: float = 0.5,
    **options,
) -> SphericalLagrangian:
    """Evrard (1988): rho = M / (2 pi R^2 r) out to R, at rest, e = u0 G M / R. M(<r) = M r^2 / R^2;
    nodes at r_i = R (i / N)^spacing: 0.5 (the default) gives equal-mass shells, 1 equal-width
    ones (the centre finer, the envelope coarser in mass; their energies converge more slowly,
    docs/verification-3d.md)."""
    radii = radius * (np.arange(shells + 1) / shells) ** spacing
    return SphericalLagrangian(
        radii=radii,
        velocities=np.zeros(shells + 1),
        shell_masses=mass * np.diff((radii / radius) ** 2),
        energy=np.full(shells, u0 * G * mass / radius),
        gamma=gamma,
        G=G,
        **options,
    )


def uniform_sphere(
    shells: int, radius: float, density: float = 1.0, energy=None, G: float = 0.0, gamma: float = 5.0 / 3.0, **options
) -> SphericalLagrangian:
    """A uniform sphere at rest on shells of equal width; ``energy``: per-shell specific energy
    (an array of N), default 0 (cold)."""
    radii = np.linspace(0.0, radius, shells + 1)
    masses = density * FOUR_PI / 3.0 * np.diff(radii**3)
    e = np.zeros(shells) if energy is None else np.asarray(energy, dtype=float)
    return SphericalLagrangian(
        radii=radii, velocities=np.zeros(shells + 1), shell_masses=masses, energy=e, gamma=gamma, G=G, **options
    )
