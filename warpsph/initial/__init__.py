"""Initial conditions: which builder a scene's ``initial.kind`` uses."""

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


def build_initial(scene) -> Setup:
    init = scene["initial"]
    if init["kind"] == "riemann_tube":
        from .tube import riemann_tube

        smoothing = scene["hydro"]["smoothing"]
        h = smoothing["length"] if smoothing["mode"] == "constant" else None
        return Setup(riemann_tube(init, scene["gas"]["gamma"], h), Units())
    if init["kind"] == "planets":
        from .planets import planets_setup

        return planets_setup(scene)
    eta = scene["hydro"]["smoothing"]["eta"]
    if init["kind"] == "sedov_blast":
        from .sedov_blast import sedov_blast

        return Setup(sedov_blast(init, scene["gas"]["gamma"], eta), Units())
    if init["kind"] == "evrard_sphere":
        from .evrard import evrard_sphere

        G = scene["gravity"]["G"]
        return Setup(evrard_sphere(init, G, eta), Units(), internal={"G": G})
    if init["kind"] == "sod_box":
        from .sod_box import sod_box

        particles, box = sod_box(init, scene["gas"]["gamma"], eta)
        return Setup(particles, Units(), internal={"periodic_box": box})
    raise AssertionError(init["kind"])
