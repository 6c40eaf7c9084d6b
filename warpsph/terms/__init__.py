"""Physics terms beyond the hydro pair loops: a registry the force model builds from.

A term is a :class:`Term` (terms/base.py) and says what it is and does at each point of a run:

    wanted(params, scheme)   classmethod: whether a run with these parameters has the term
    fields(params, scheme)   classmethod: the per-particle fields it owns (fields.Field; they are
                             allocated in the run's fields.Fields before the term is built, and
                             a field's ``checkpoint`` name puts it in checkpoints)
    build(setup)             classmethod: the term of one run from a TermSetup (default cls(setup))
    accumulate(F)            add its contribution to F = dY/dt (after the hydro forces)
    end_of_step(Y, dt)       once per step, after the step's last evaluation (device launches only;
                             dt is the one-element device array of the step just taken; row-local
                             launches go through setup.launcher.row_launch, so that they join the
                             step's row segment)
    energy()                 its energy in internal units (host copy), or None
    checkpoint_state()       dataset name -> device array a resume needs beyond its declared fields
    long_range               True: individual time steps may evaluate it once per block

``registry.TERMS`` lists every term in end-of-step order; ``force_model.ForceModel`` builds the wanted
ones, calls accumulate in that order after the hydro forces in ``rhs`` and end_of_step in
``end_of_step``; checkpoints (io/checkpoint.py) and diagnostics collect the fields and energy().
Terms that act inside the pair loop (the viscosity form, artificial conductivity) are pair
functions instead, in kernels/pairs/ (docs/design.md: "How to add a term").

Adding a term: one file here with its Term subclass, its entry in registry.TERMS (a class, or
``Lazy("module:Class", section=...)`` to import it only when its scene section is present), and
its scene section (scene.SCHEMA, params.py). model/force_model.py needs no edit.

The terms now: the viscosity switch (per-particle alpha_i), the periodic box (wrap),
self-gravity (warpsph.terms.self_gravity.SelfGravity, lazy) and an external point mass (point_mass.PointMass,
lazy).
"""

from .base import Term, TermSetup
from .periodic_box import PeriodicBox
from .registry import TERMS, Lazy, wanted_terms
from .viscosity_switch import ViscositySwitch

__all__ = ["TERMS", "Lazy", "PeriodicBox", "Term", "TermSetup", "ViscositySwitch", "wanted_terms"]
