"""What an initial-condition builder returns."""

from __future__ import annotations

from dataclasses import dataclass, field

from warpsph.config.units import Units
from warpsph.model.state import InitialParticles


@dataclass
class Setup:
    """Initial particles in internal units, the unit system, and internal-unit constants
    (``G``, ``length``: the internal unit of length in scene units, ``periodic_box``)."""

    particles: InitialParticles
    units: Units
    internal: dict = field(default_factory=dict)
