"""The interface of a physics term beyond the hydro pair loops (see warpsph.terms)."""

from __future__ import annotations

from dataclasses import dataclass

import warp as wp

from warpsph.config.units import Units


@dataclass(frozen=True)
class TermSetup:
    """What a term is built from, once: the run's parameters (params.Params) and scheme, the
    state, the field container (fields.Fields, the term's declared fields already allocated),
    the model's launcher (parallel.Launcher: row-local and split launches), its neighbour grid,
    ``internal``: what the initial conditions set in internal units (``G``, ...), and ``units``:
    the run's internal units in scene units (units.Units), for a term whose scene section is
    written in scene units."""

    params: object
    scheme: object
    state: object
    fields: object
    launcher: object
    grid: object
    internal: dict
    units: Units


class Term:
    """A term that does nothing at any point; subclasses override what they need.

    ``long_range``: a term individual time steps may evaluate once per block for every particle
    (self-gravity; ForceModel.rhs(..., gravity=False) leaves it out)."""

    name = "term"
    long_range = False

    @classmethod
    def wanted(cls, params, scheme) -> bool:
        """Whether a run with these parameters has this term."""
        return False

    @classmethod
    def fields(cls, params, scheme) -> list:
        """The per-particle fields (fields.Field) this term owns, allocated before it is built."""
        return []

    @classmethod
    def build(cls, setup: TermSetup) -> Term:
        """The term of one run (default: ``cls(setup)``)."""
        return cls(setup)

    def accumulate(self, F: wp.array) -> None:
        pass

    def end_of_step(self, Y: wp.array, dt: wp.array) -> None:
        pass

    def checkpoint_state(self) -> dict:
        """dataset name -> device array a resume needs that is not a declared field."""
        return {}

    def energy(self) -> float | None:
        return None
