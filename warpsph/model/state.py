"""Particle arrays on a device: the state rows, their derivatives and the per-particle quantities
every scene needs (the arrays of optional terms belong to the force model)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

PRECISIONS = {"float32": (wp.float32, wp.vec3f, np.float32), "float64": (wp.float64, wp.vec3d, np.float64)}

# Columns of a state row Y[i] and of its derivative row F[i].
POSITION = slice(0, 3)
VELOCITY = slice(3, 6)
ENERGY = 6
COLUMNS = 7


@dataclass
class InitialParticles:
    """Host-side initial conditions in internal units; shapes (N, 3) or (N,)."""

    positions: np.ndarray
    velocities: np.ndarray
    masses: np.ndarray
    internal_energy: np.ndarray
    smoothing_length: np.ndarray
    particle_id: np.ndarray
    body: np.ndarray | None = None

    @property
    def count(self) -> int:
        return len(self.masses)


class ParticleState:
    """Device arrays of one run.

    Y  [N, 7]  state rows (x, y, z, vx, vy, vz, e)       [length, length/time, energy/mass]
    F  [N, 7]  their time derivatives (v, a, de/dt)
    mass, smoothing_length, density, pressure, p_over_rho2 (p/rho^2), sound_speed (adiabatic),
    omega (grad-h factor),
    viscous_phi_max (max_j -phi_ij of approaching pairs, for the CFL limit), dt_limit (per-particle step limit),
    scratch, active (1 where a force evaluation updates the particle: all of them, except on the
    substeps of individual time steps, integrators.IndividualLeapfrog).
    Host-only: particle_id, body.
    """

    def __init__(self, initial: InitialParticles, dimension: int, precision: str, device):
        self.scalar, self.vector, self.numpy_type = PRECISIONS[precision]
        self.precision = precision
        self.device = device
        self.dimension = dimension
        n = self.count = initial.count
        rows = np.zeros((n, COLUMNS), dtype=np.float64)
        rows[:, POSITION] = initial.positions
        rows[:, VELOCITY] = initial.velocities
        rows[:, ENERGY] = initial.internal_energy
        self.Y = wp.array(rows.astype(self.numpy_type), dtype=self.scalar, device=device)
        self.F = wp.zeros((n, COLUMNS), dtype=self.scalar, device=device)
        self.points = wp.zeros(n, dtype=self.vector, device=device)
        self.mass = self.array(initial.masses)
        self.smoothing_length = self.array(initial.smoothing_length)
        self.density = self.zeros()
        self.pressure = self.zeros()
        self.p_over_rho2 = self.zeros()
        self.sound_speed = self.zeros()
        self.omega = self.zeros()
        self.viscous_phi_max = self.zeros()
        self.dt_limit = self.zeros()
        self.scratch = self.zeros()
        self.active = wp.ones(n, dtype=self.scalar, device=device)
        self.particle_id = np.asarray(initial.particle_id, dtype=np.int64)
        self.body = None if initial.body is None else np.asarray(initial.body, dtype=np.int32)

    def array(self, values) -> wp.array:
        return wp.array(np.asarray(values, dtype=self.numpy_type), dtype=self.scalar, device=self.device)

    def zeros(self) -> wp.array:
        return wp.zeros(self.count, dtype=self.scalar, device=self.device)

    def host(self) -> dict:
        """Copy the particle data to the host (outputs only; never inside the step loop)."""
        Y = self.Y.numpy().astype(np.float64)
        return {
            "positions": Y[:, POSITION].copy(),
            "velocities": Y[:, VELOCITY].copy(),
            "internal_energy": Y[:, ENERGY].copy(),
            "masses": self.mass.numpy().astype(np.float64),
            "smoothing_length": self.smoothing_length.numpy().astype(np.float64),
            "density": self.density.numpy().astype(np.float64),
            "pressure": self.pressure.numpy().astype(np.float64),
            "particle_id": self.particle_id,
            "body": self.body,
        }
