"""Typed, frozen parameters of a run, one dataclass per scene section.

The configuration layer (scene.py) reads, validates and defaults a scene as a nested dict;
``Params.from_scene`` turns that dict into these dataclasses once, and nothing below the
configuration layer sees the dict: the force model, the terms, the integrators, the initial
conditions, the outputs and the verifications take the section they need, by attribute
(``params.gas.gamma``, ``params.hydro.viscosity.alpha``).

Each field is named as its scene key (docs in scene.SCHEMA); lists become tuples, optional
sections that a scene leaves out are None.

An ``initial`` section's dataclass also says what the rest of the code needs to know about its
kind without asking for its name: ``dimension``, ``periodic_box()``, ``particle_count()`` (the
preflight's estimate, before anything is built), ``signal_speed(gamma)`` (the largest sound plus
flow speed where the scene alone gives it) and ``has_bodies`` (its particles belong to bodies). How a
kind is built is initial/kinds.py's. tests/test_params.py checks that every dataclass here
has exactly its schema section's keys, so the two cannot drift apart.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

#: (box_lo, period) per axis of a box without periodic axes (period 0 = open)
OPEN_BOX = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class SceneInfo:
    name: str
    description: str
    precision: str  # float64 | float32
    device: str


@dataclass(frozen=True)
class UnitsParams:
    system: str  # dimensionless | SI


@dataclass(frozen=True)
class GasParams:
    gamma: float  # adiabatic index, p = (gamma - 1) rho e (7)


@dataclass(frozen=True)
class FluidState:
    """One side of a Riemann problem [scene units]."""

    density: float
    pressure: float
    velocity: float


class InitialParams:
    """What every ``initial`` kind says about itself (defaults: 3-D, open, no bodies)."""

    dimension: ClassVar[int] = 3
    has_bodies: ClassVar[bool] = False  # the particles belong to bodies (initial.bodies)

    def periodic_box(self) -> tuple:
        """(box_lo, period) per axis, period 0 = open."""
        return OPEN_BOX

    def particle_count(self) -> tuple[int, str]:
        """(particles asked for, the key that sets them); files count 0 (their size bounds them)."""
        return int(self.particles), "initial.particles"

    def signal_speed(self, gamma: float) -> float | None:
        """The largest sound plus flow speed of the initial state (scene units), None where unknown."""
        return None


@dataclass(frozen=True)
class RiemannTubeParams(InitialParams):
    x_range: tuple
    interface: float
    particles: int
    boundary: str  # free | periodic
    left: FluidState
    right: FluidState
    kind: str = "riemann_tube"
    dimension: ClassVar[int] = 1

    def periodic_box(self) -> tuple:
        """The periodic tube: the tube and its mirror image along x."""
        if self.boundary != "periodic":
            return OPEN_BOX
        lo, hi = self.x_range
        return (float(lo), 0.0, 0.0), (2.0 * (hi - lo), 0.0, 0.0)

    def particle_count(self) -> tuple[int, str]:
        factor = 2 if self.boundary == "periodic" else 1  # the periodic tube adds its mirror image
        return factor * int(self.particles), "initial.particles"

    def signal_speed(self, gamma: float) -> float:
        return max(math.sqrt(gamma * s.pressure / s.density) + abs(s.velocity) for s in (self.left, self.right))


@dataclass(frozen=True)
class BodyParams:
    """One planet of ``initial.planets.bodies`` (scene.PLANET_BODY) [SI]."""

    source: str  # polytrope | lab_file | snapshot
    file: str | None
    particles: int
    mass: float
    radius: float
    polytropic_index: float | None
    seed: int
    position: tuple
    velocity: tuple
    spin: tuple


@dataclass(frozen=True)
class RelaxParams:
    dynamical_times: float
    max_dynamical_times: float
    settled_kinetic_energy: float
    settled_r90_change: float
    damping_time: float
    cache: bool
    cache_dir: str | None


@dataclass(frozen=True)
class PlanetsParams(InitialParams):
    bodies: tuple[BodyParams, ...]
    separation: float | None
    impact_parameter: float
    relative_speed: float | None
    relax: RelaxParams
    kind: str = "planets"
    has_bodies: ClassVar[bool] = True

    def particle_count(self) -> tuple[int, str]:
        return sum(int(b.particles) for b in self.bodies if b.source == "polytrope"), "initial.bodies[k].particles"


@dataclass(frozen=True)
class SedovBlastParams(InitialParams):
    particles: int
    box_size: float
    density: float
    energy: float
    ambient_pressure: float
    kind: str = "sedov_blast"


@dataclass(frozen=True)
class SodBoxParams(InitialParams):
    x_range: tuple
    interface: float
    cross_section: float
    particles: int
    jitter: float
    seed: int
    left: FluidState
    right: FluidState
    kind: str = "sod_box"

    def periodic_box(self) -> tuple:
        """Periodic in x (the tube and its mirror image) and across (the cross section L in y, z)."""
        lo, hi = self.x_range
        across = float(self.cross_section)
        return (float(lo), 0.0, 0.0), (2.0 * (hi - lo), across, across)


@dataclass(frozen=True)
class EvrardSphereParams(InitialParams):
    particles: int
    mass: float
    radius: float
    thermal_energy: float
    kind: str = "evrard_sphere"


#: initial.kind -> its parameters
INITIAL_PARAMS = {
    "riemann_tube": RiemannTubeParams,
    "planets": PlanetsParams,
    "sedov_blast": SedovBlastParams,
    "sod_box": SodBoxParams,
    "evrard_sphere": EvrardSphereParams,
}


@dataclass(frozen=True)
class SmoothingParams:
    mode: str | None  # constant | adaptive (None: the initial conditions' default)
    length: float | None
    eta: float  # h = eta (m/rho)^(1/d)
    tolerance: float
    max_iterations: int
    fast: bool


@dataclass(frozen=True)
class ViscosityParams:
    alpha: float
    beta: float
    epsilon: float
    sound_speed: str  # adiabatic | report
    form: str  # monaghan | signal_velocity
    switch: str  # none | morris_monaghan | cullen_dehnen
    alpha_min: float
    decay: float
    balsara: bool


@dataclass(frozen=True)
class ConductivityParams:
    alpha_u: float
    signal: str  # pressure | velocity


@dataclass(frozen=True)
class HydroParams:
    kernel: str
    smoothing: SmoothingParams
    viscosity: ViscosityParams
    conductivity: ConductivityParams | None


@dataclass(frozen=True)
class IntegratorParams:
    method: str  # leapfrog | rk4 | rk45
    dt: float | str  # a fixed step, or "adaptive"
    courant: float
    force_factor: float
    rtol: float
    atol: float
    allow_unstable_dt: bool
    max_steps: int
    timesteps: str  # global | individual
    time_bins: int
    limiter: bool
    gravity_factor: float
    hydro_kicks: str  # particle | pairwise
    gravity_steps: str  # block | split | particle

    @property
    def individual(self) -> bool:
        return self.timesteps == "individual"


@dataclass(frozen=True)
class TimeParams:
    t_end: float
    output_interval: float


@dataclass(frozen=True)
class OutputParams:
    vtk: bool
    snapshots: bool


@dataclass(frozen=True)
class CheckpointParams:
    interval: float | None
    wall_interval: float | None
    keep: int


@dataclass(frozen=True)
class GravityParams:
    G: float
    method: str  # auto | direct | tree
    opening_angle: float
    leaf_size: int
    group_size: int
    softening: float | str  # a fixed Plummer-equivalent epsilon [scene units], or "adaptive"


@dataclass(frozen=True)
class PointMassParams:
    """An external point mass (terms/point_mass.py) [scene units]."""

    mass: float
    position: tuple  # (x, y, z)
    softening: float  # Plummer epsilon; 0: Newtonian
    G: float


@dataclass(frozen=True)
class VerificationParams:
    exact: str  # riemann | sedov | spherical_collapse
    window: tuple
    shells: int

    #: verification.exact -> the initial.kind values its exact solution applies to (checked when
    #: a scene is read; verify/registry.py scores them)
    APPLIES_TO: ClassVar[dict] = {
        "riemann": ("riemann_tube", "sod_box"),
        "sedov": ("sedov_blast",),
        "spherical_collapse": ("evrard_sphere",),
    }


@dataclass(frozen=True)
class RenderParams:
    movie: bool
    stills: bool
    color_by: str
    size: str
    fps: int


@dataclass(frozen=True)
class Params:
    """Every section of a resolved scene, typed; ``base_dir`` resolves the scene's relative paths."""

    scene: SceneInfo
    units: UnitsParams
    gas: GasParams
    initial: RiemannTubeParams | PlanetsParams | SedovBlastParams | SodBoxParams | EvrardSphereParams
    hydro: HydroParams
    integrator: IntegratorParams
    time: TimeParams
    output: OutputParams
    checkpoints: CheckpointParams
    gravity: GravityParams | None
    point_mass: PointMassParams | None
    verification: VerificationParams | None
    render: RenderParams | None
    base_dir: Path = Path(".")

    @classmethod
    def from_scene(cls, scene) -> Params:
        """The parameters of a resolved scene (a scene.Scene, or its ``data`` dict)."""
        data = getattr(scene, "data", scene)
        base = scene.base_dir if hasattr(scene, "base_dir") else Path.cwd()
        values = {}
        for f in dataclasses.fields(cls):
            if f.name == "base_dir":
                continue
            section = data[f.name]
            if f.name == "initial":
                values[f.name] = initial_params(section)
            else:
                values[f.name] = None if section is None else _build(_section_type(cls, f.name), section, f.name)
        return cls(**values, base_dir=base)

    @property
    def dimension(self) -> int:
        return self.initial.dimension


def initial_params(section: dict) -> InitialParams:
    """The dataclass of a resolved ``initial`` section (its ``kind`` picks the class)."""
    body = {k: v for k, v in section.items() if k != "kind"}
    return _build(INITIAL_PARAMS[section["kind"]], body, "initial")


def _section_type(cls, name: str) -> type:
    """The dataclass of field ``name`` (an ``X | None`` hint gives X)."""
    hint = typing.get_type_hints(cls)[name]
    for arg in typing.get_args(hint) or (hint,):
        if dataclasses.is_dataclass(arg):
            return arg
    raise TypeError(f"{cls.__name__}.{name} is not a section")


def _build(cls, mapping: dict, path: str):
    """``cls`` from a resolved scene section; its keys must be exactly the dataclass's fields
    (``kind`` of an initial-condition dataclass aside, which has a default)."""
    names = {f.name for f in dataclasses.fields(cls) if f.name != "kind"}
    if set(mapping) != names:
        raise TypeError(f"{path}: the scene has keys {sorted(mapping)}, {cls.__name__} has {sorted(names)}")
    hints = typing.get_type_hints(cls)
    values = {}
    for name, value in mapping.items():
        hint = hints[name]
        nested = [a for a in (typing.get_args(hint) or (hint,)) if dataclasses.is_dataclass(a)]
        if typing.get_origin(hint) is tuple and nested:  # a list of sections (planets.bodies)
            values[name] = tuple(_build(nested[0], b, f"{path}.{name}[{i}]") for i, b in enumerate(value))
        elif nested and value is not None:
            values[name] = _build(nested[0], value, f"{path}.{name}")
        else:
            values[name] = _frozen(value)
    return cls(**values)


def _frozen(value):
    if isinstance(value, list):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, dict):
        raise TypeError("a mapping where a value was expected")
    return value
