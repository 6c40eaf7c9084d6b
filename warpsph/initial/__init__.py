"""Initial conditions: the particles a scene starts from, built by its ``initial.kind``
(what a kind is: its params dataclass, config/params.py; how it is built: initial/kinds.py)."""

from __future__ import annotations

from .setup import Setup


def build_initial(params, device: str | None = None) -> Setup:
    """The initial particles of ``params.initial.kind`` (initial/kinds.py)."""
    from .kinds import BUILDERS

    return BUILDERS[params.initial.kind](params, device)


__all__ = ["Setup", "build_initial"]
