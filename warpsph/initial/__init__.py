"""Initial conditions: the particles a scene starts from, built by its ``initial.kind``
(the registry of kinds is initial/kinds.py)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..state import InitialParticles
from ..units import Units


@dataclass
class Setup:
    """Initial particles in internal units, the unit system, and internal-unit constants."""

    particles: InitialParticles
    units: Units
    internal: dict = field(default_factory=dict)


def build_initial(params, device: str | None = None) -> Setup:
    """The initial particles of ``params.initial.kind`` (initial/kinds.py)."""
    from .kinds import BUILDERS

    return BUILDERS[params.initial.kind](params, device)
