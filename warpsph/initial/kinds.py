"""The registry of initial-condition kinds: one entry per ``initial.kind``.

An entry says what the rest of the code needs to know about a kind without asking for its name:
its dimension, its periodic box, how many particles it asks for (for the preflight's estimates,
before anything is built), the largest signal speed of its initial state where the scene alone
gives it (the preflight's step bound), whether its particles form bodies, and how to build it.
A new kind is one builder module, its ``*Params`` dataclass (params.py) with its schema section
(scene.py), and one entry here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from ..params import Params
from ..units import Units
from . import Setup

#: (box_lo, period) per axis of a box without periodic axes (period 0 = open)
OPEN_BOX = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class InitialKind:
    """What one ``initial.kind`` is: see the module docstring."""

    name: str
    dimension: int
    #: (params, device) -> Setup
    build: Callable[..., Setup]
    #: initial params -> (particles asked for, the key that sets them); files count 0 (their size bounds them)
    particle_count: Callable[..., tuple[int, str]]
    #: initial params -> (box_lo, period)
    periodic_box: Callable[..., tuple] = lambda init: OPEN_BOX
    #: params -> the largest sound plus flow speed of the initial state (scene units), None where unknown
    signal_speed: Callable[..., float | None] = lambda params: None
    #: its particles belong to bodies (initial.bodies): the diagnostics follow each body's radii,
    #: a study reports the planet metrics (study_report.py)
    bodies: bool = False


def _particles(init) -> tuple[int, str]:
    return int(init.particles), "initial.particles"


# --------------------------------------------------------------------------- riemann_tube


def _build_tube(params: Params, device) -> Setup:
    from .tube import riemann_tube

    smoothing = params.hydro.smoothing
    h = smoothing.length if smoothing.mode == "constant" else None
    return Setup(riemann_tube(params.initial, params.gas.gamma, h), Units())


def _tube_particles(init) -> tuple[int, str]:
    factor = 2 if init.boundary == "periodic" else 1  # the periodic tube adds its mirror image
    return factor * int(init.particles), "initial.particles"


def _tube_box(init) -> tuple:
    if init.boundary != "periodic":
        return OPEN_BOX
    lo, hi = init.x_range
    return (float(lo), 0.0, 0.0), (2.0 * (hi - lo), 0.0, 0.0)


def _tube_signal_speed(params: Params) -> float:
    gamma = params.gas.gamma
    init = params.initial
    return max(math.sqrt(gamma * s.pressure / s.density) + abs(s.velocity) for s in (init.left, init.right))


# --------------------------------------------------------------------------- sod_box


def _build_sod_box(params: Params, device) -> Setup:
    from .sod_box import sod_box

    particles, box = sod_box(params.initial, params.gas.gamma, params.hydro.smoothing.eta)
    return Setup(particles, Units(), internal={"periodic_box": box})


def _sod_box_box(init) -> tuple:
    lo, hi = init.x_range
    across = float(init.cross_section)
    return (float(lo), 0.0, 0.0), (2.0 * (hi - lo), across, across)


# --------------------------------------------------------------------------- sedov_blast, evrard_sphere


def _build_sedov(params: Params, device) -> Setup:
    from .sedov_blast import sedov_blast

    return Setup(sedov_blast(params.initial, params.gas.gamma, params.hydro.smoothing.eta), Units())


def _build_evrard(params: Params, device) -> Setup:
    from .evrard import evrard_sphere

    G = params.gravity.G
    return Setup(evrard_sphere(params.initial, G, params.hydro.smoothing.eta), Units(), internal={"G": G})


# --------------------------------------------------------------------------- planets


def _build_planets(params: Params, device) -> Setup:
    from .planets import planets_setup

    return planets_setup(params, device=device)


def _planet_particles(init) -> tuple[int, str]:
    counts = [int(b.particles) for b in init.bodies if b.source == "polytrope"]
    return sum(counts), "initial.bodies[k].particles"


KINDS: dict[str, InitialKind] = {
    kind.name: kind
    for kind in (
        InitialKind("riemann_tube", 1, _build_tube, _tube_particles, _tube_box, _tube_signal_speed),
        InitialKind("sod_box", 3, _build_sod_box, _particles, _sod_box_box),
        InitialKind("sedov_blast", 3, _build_sedov, _particles),
        InitialKind("evrard_sphere", 3, _build_evrard, _particles),
        InitialKind("planets", 3, _build_planets, _planet_particles, bodies=True),
    )
}


def initial_kind(init) -> InitialKind:
    """The registry entry of an ``initial`` section (its params dataclass)."""
    return KINDS[init.kind]


def periodic_box(init) -> tuple:
    """(box_lo, period) of the initial conditions ``init`` (params.initial), per axis, period 0 =
    open: the periodic tube with its mirror image along x; the 3-D Sod box, that along x and the
    cross section in y and z (initial/sod_box.py); every other kind is open."""
    return initial_kind(init).periodic_box(init)


def dimension(init) -> int:
    """The dimension of the initial conditions ``init`` (params.initial)."""
    return initial_kind(init).dimension
