"""The physics terms a run may have, in the order of their end-of-step updates.

An entry is a Term class, or a :class:`Lazy` one: a "module:Class" path and the scene section
it needs, imported only for runs whose parameters have that section (self-gravity: no gravity
module is imported, hence compiled, for a scene without ``gravity``).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from .periodic_box import PeriodicBox
from .viscosity_switch import ViscositySwitch


@dataclass(frozen=True)
class Lazy:
    """A term imported only when ``params.<section>`` is present (then its wanted() decides)."""

    path: str  # "package.module:Class"
    section: str

    def resolve(self, params):
        if getattr(params, self.section) is None:
            return None
        module, name = self.path.split(":")
        return getattr(importlib.import_module(module), name)


#: every term, in end-of-step order (the switch's alpha_i, the periodic wrap, self-gravity, an
#: external point mass)
TERMS = (
    ViscositySwitch,
    PeriodicBox,
    Lazy("warpsph.terms.self_gravity:SelfGravity", section="gravity"),
    Lazy("warpsph.terms.point_mass:PointMass", section="point_mass"),
)


def wanted_terms(params, scheme) -> list:
    """The Term classes of a run (params.Params, scheme.HydroScheme), in TERMS order."""
    out = []
    for entry in TERMS:
        cls = entry.resolve(params) if isinstance(entry, Lazy) else entry
        if cls is not None and cls.wanted(params, scheme):
            out.append(cls)
    return out
