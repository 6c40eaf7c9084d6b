"""Unit systems: what the scene is written in, and the internal units the kernels run in.

Shock tubes are dimensionless and run as written. Planet scenes are written in SI; internally
they run in units with G = 1, length = the first planet's radius and mass = its mass, so that
values are O(1) and float32 neither overflows nor loses G m (G m ~ 1e17 in SI).
Outputs are written in the scene's units, with SWIFT's /Units conversion factors to cgs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Units:
    """Internal units expressed in scene units (scene value = internal value * factor)."""

    length: float = 1.0
    mass: float = 1.0
    time: float = 1.0
    system: str = "dimensionless"

    @property
    def velocity(self) -> float:
        return self.length / self.time

    @property
    def specific_energy(self) -> float:
        return self.velocity**2

    @property
    def density(self) -> float:
        return self.mass / self.length**3

    @property
    def pressure(self) -> float:
        return self.mass / (self.length * self.time**2)

    @property
    def energy(self) -> float:
        return self.mass * self.velocity**2

    def cgs_factors(self) -> dict:
        """SWIFT's /Units: the scene units in cgs, by base symbol (U_M, U_L, U_t, U_I, U_T)."""
        if self.system == "SI":
            return {"U_M": 1000.0, "U_L": 100.0, "U_t": 1.0, "U_I": 1.0, "U_T": 1.0}
        return {"U_M": 1.0, "U_L": 1.0, "U_t": 1.0, "U_I": 1.0, "U_T": 1.0}

    def internal_cgs_factors(self) -> dict:
        """SWIFT's /InternalCodeUnits: the units the kernels run in, in cgs."""
        scene = self.cgs_factors()
        return {
            **scene,
            "U_M": scene["U_M"] * self.mass,
            "U_L": scene["U_L"] * self.length,
            "U_t": scene["U_t"] * self.time,
        }


def gravitational_units(length_m: float, mass_kg: float, G_si: float) -> Units:
    """Internal units with G = 1: time = sqrt(L^3 / (G M))."""
    return Units(length=length_m, mass=mass_kg, time=math.sqrt(length_m**3 / (G_si * mass_kg)), system="SI")
