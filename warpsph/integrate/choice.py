"""The integrator of a run: the global-step ones (integrators.py) or individual time steps
(timesteps.py), chosen by ``integrator.timesteps`` and ``integrator.method``.

Its own module so that integrators.py does not import timesteps.py, which builds on it (the
cycle integrators <-> timesteps).
"""

from __future__ import annotations

from warpsph.integrate.integrators import INTEGRATORS, Integrator


def make_integrator(model, params) -> Integrator:
    """The integrator of ``model`` for a run's parameters (params.Params)."""
    if model.scheme.individual:  # integrator.timesteps: individual (scheme.TimeSteps)
        # imported here: its kernel modules take ~0.1 s to import, which a global-step run skips
        from warpsph.integrate.timesteps import IndividualLeapfrog

        return IndividualLeapfrog(model, params.integrator)
    return INTEGRATORS[params.integrator.method](model, params.integrator)
