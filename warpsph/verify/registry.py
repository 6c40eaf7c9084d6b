"""The registry of verifications: one entry per ``verification.exact``.

An entry says which initial-condition kinds its exact solution applies to, when it scores (on
the final particles at t_end, or on the diagnostics of every output), how (``score``), under
which key summary.json holds its figures, and which figure a study reports as its accuracy by
default (studies/report.py). A new verification is its comparison function and one entry here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from warpsph.config.params import Params, VerificationParams
from warpsph.verify.riemann_errors import riemann_errors


@dataclass(frozen=True)
class Verification:
    """One ``verification.exact``: see the module docstring."""

    exact: str
    applies_to: tuple[str, ...]  # initial.kind values
    scores_on: str  # "final": the particles at t_end; "outputs": the diagnostics of every output
    summary_key: str
    study_metric: str
    #: (params, final particles, t_end, output records) -> the figures, all in scene units
    score: Callable[[Params, dict, float, list], dict]


def _riemann(params: Params, final: dict, t: float, records: list) -> dict:
    return riemann_errors(params, final, t)


def _sedov(params: Params, final: dict, t: float, records: list) -> dict:
    from warpsph.verify.spherical_errors import sedov_errors  # when used: exact/sedov.py loads scipy

    return sedov_errors(params, final, t)


def _collapse(params: Params, final: dict, t: float, records: list) -> dict:
    from warpsph.verify.spherical_errors import collapse_energies  # when used, as _sedov's

    return collapse_energies(params, records)


_APPLIES = VerificationParams.APPLIES_TO  # which kinds each applies to: the configuration's

VERIFICATIONS: dict[str, Verification] = {
    v.exact: v
    for v in (
        Verification("riemann", _APPLIES["riemann"], "final", "l1_errors", "l1_density", _riemann),
        Verification("sedov", _APPLIES["sedov"], "final", "sedov", "shock_radius_error", _sedov),
        Verification(
            "spherical_collapse",
            _APPLIES["spherical_collapse"],
            "outputs",
            "spherical_collapse",
            "collapse_energy_error",
            _collapse,
        ),
    )
}


def verification_of(params: Params) -> Verification | None:
    """The verification a scene asks for (its ``verification`` section), None without one."""
    return None if params.verification is None else VERIFICATIONS[params.verification.exact]


def verify(params: Params, final: dict, t: float, records: list) -> dict:
    """summary.json's verification entry of a finished run: {summary_key: figures}, {} without one."""
    check = verification_of(params)
    return {} if check is None else {check.summary_key: check.score(params, final, t, records)}
