"""How each ``initial.kind`` is built: one builder per kind.

What a kind *is* (its dimension, periodic box, particle count for the preflight, signal speed,
whether its particles form bodies) is said by its parameters' dataclass (params.py), so the
configuration layer and the force model know it without this package. A new kind is one
builder module, its ``*Params`` dataclass (params.py) with its schema section (scene.py), and
one entry in BUILDERS here.
"""

from __future__ import annotations

from typing import Callable

from warpsph.config.params import Params
from warpsph.config.units import Units

from .setup import Setup


def _build_tube(params: Params, device) -> Setup:
    from .tube import riemann_tube

    smoothing = params.hydro.smoothing
    h = smoothing.length if smoothing.mode == "constant" else None
    return Setup(riemann_tube(params.initial, params.gas.gamma, h), Units())


def _build_sod_box(params: Params, device) -> Setup:
    from .sod_box import sod_box

    particles, box = sod_box(params.initial, params.gas.gamma, params.hydro.smoothing.eta)
    return Setup(particles, Units(), internal={"periodic_box": box})


def _build_sedov(params: Params, device) -> Setup:
    from .sedov_blast import sedov_blast

    return Setup(sedov_blast(params.initial, params.gas.gamma, params.hydro.smoothing.eta), Units())


def _build_evrard(params: Params, device) -> Setup:
    from .evrard import evrard_sphere

    G = params.gravity.G
    return Setup(evrard_sphere(params.initial, G, params.hydro.smoothing.eta), Units(), internal={"G": G})


def _build_planets(params: Params, device) -> Setup:
    from .planets import planets_setup

    return planets_setup(params, device=device)


#: initial.kind -> (params, device) -> Setup (the particles in internal units, the units, internal)
BUILDERS: dict[str, Callable[[Params, str | None], Setup]] = {
    "riemann_tube": _build_tube,
    "sod_box": _build_sod_box,
    "sedov_blast": _build_sedov,
    "evrard_sphere": _build_evrard,
    "planets": _build_planets,
}
