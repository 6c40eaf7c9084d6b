"""When a planet's damped relaxation has settled: the stop rule, fed once per dynamical time.

A planet sampled by particles (a polytrope, or a lab planet file) needs a different time to reach
its SPH equilibrium: a polytrope settles in a few t_dyn, the lab's Planet300.dat still expands after
5 t_dyn (its r90 then drifts by 5 % over the next 15 t_dyn of free evolution). So the relaxation
runs at least ``min_dynamical_times`` and then stops at the first whole t_dyn where

    E_kin / (G M^2 / R)                           < kinetic_tolerance   (what the damping still removes)
    |r90(t) - r90(t - 2 t_dyn)| / (2 r90(t))      < r90_tolerance       (the planet no longer grows)

r90's change per t_dyn taken over the last two t_dyn: r90 of a few hundred particles on shells
moves in steps of a few 1e-3 as particles cross it, which a one-t_dyn difference mistakes for
growth or calm; over two t_dyn the lab file's steady expansion (1 % per t_dyn at 5 t_dyn) stands
out from a polytrope's jitter. Or it stops at ``max_dynamical_times`` (the cap, reported as not settled).
t_dyn = sqrt(R^3 / (G M)); in the body's own units (G = M = R = 1, see warpsph/initial/planets.py) E_kin is already
in G M^2 / R.

The rule knows nothing of the time loop: it is handed (t / t_dyn, E_kin, r90) after each whole t_dyn
and answers with a Verdict; ``relax.relax_body`` calls it.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Verdict:
    stop: bool
    settled: bool
    reason: str  # one line: what was measured against what


@dataclass
class SettleCriterion:
    min_dynamical_times: float
    max_dynamical_times: float
    kinetic_tolerance: float
    r90_tolerance: float
    history: list = field(default_factory=list)  # (t / t_dyn, E_kin, r90, r90 change per t_dyn over 2 t_dyn)

    def update(self, t_dyn_elapsed: float, kinetic_energy: float, r90: float) -> Verdict:
        """The diagnostics at ``t_dyn_elapsed`` (a whole number of t_dyn): stop or continue, and why."""
        two_back = self.history[-2][2] if len(self.history) >= 2 else None
        change = abs(r90 - two_back) / (2.0 * r90) if two_back is not None else float("inf")
        self.history.append((t_dyn_elapsed, kinetic_energy, r90, change))
        figures = (
            f"E_kin {kinetic_energy:.2e} G M^2/R (< {self.kinetic_tolerance:g}), "
            f"r90 changing {change:.2e} per t_dyn over the last 2 t_dyn (< {self.r90_tolerance:g})"
        )
        settled = kinetic_energy < self.kinetic_tolerance and change < self.r90_tolerance
        at = f"{t_dyn_elapsed:g} t_dyn"
        if settled and t_dyn_elapsed >= self.min_dynamical_times * (1.0 - 1e-9):
            return Verdict(True, True, f"settled after {at}: {figures}")
        if t_dyn_elapsed >= self.max_dynamical_times * (1.0 - 1e-9):
            return Verdict(True, False, f"not settled after {at} (the cap, relax.max_dynamical_times): {figures}")
        return Verdict(False, False, f"{at}: {figures}")
