"""The optional per-particle fields of a run: declared per option, allocated once, in one container.

Every scene has the arrays of :class:`warpsph.model.state.ParticleState` (Y, F, mass, h, density,
pressure, ...): the kernels, integrators and outputs rely on them always being there, in a
fixed layout, so they stay in the state. What only some options need (the switch's alpha_i, the
velocity-gradient pass's Balsara factor and limiter, the neighbour reach, the adaptive-softening
zeta, the halo marks and per-particle steps of individual time steps, ...) is declared by
whoever needs it -- :func:`hydro_fields` for the hydrodynamic passes, each term for its own
(terms.Term.fields), the individual-step integrator for its own -- as :class:`Field`\\ s, and lives
in :class:`Fields`, which sits beside the state rather than containing it. An option that is off
declares nothing, so its array does not exist (``fields.get(name)`` is None; the pair kernels of
a scheme without that option never read it).

A field may name the dataset under which a checkpoint stores it (``/State/Extra/<name>``,
io/checkpoint.py): :meth:`Fields.checkpoint_arrays` is what a checkpoint writes and a resume
reads back. Arrays of the state that a resume needs (the time-step limit, density and Omega with
individual steps) are added with :meth:`Fields.keep`. The dataset names are those of the
checkpoints written before this container existed, so they still resume.
"""

from __future__ import annotations

from dataclasses import dataclass

import warp as wp

SCALAR = "scalar"  # the run's precision (state.scalar)
INT = "int"  # wp.int32


@dataclass(frozen=True)
class Field:
    """One per-particle array: ``name`` (attribute of the container), its initial value, its type,
    ``columns`` (0: one value per particle; k: an (N, k) array) and the checkpoint dataset that
    stores it (None: a resume does not need it)."""

    name: str
    fill: float = 0.0
    dtype: str = SCALAR
    columns: int = 0
    checkpoint: str | None = None


class Fields:
    """The declared fields of one run (module docstring): ``fields.alpha`` is the array of a
    declared field; ``fields.get(name)`` is it or None where no option declared it."""

    def __init__(self, state):
        self._state = state
        self._declared: dict[str, Field] = {}
        self._arrays: dict[str, wp.array] = {}
        self._checkpoint: dict[str, wp.array] = {}

    def declare(self, *fields: Field) -> None:
        """Allocate each field once (a name declared twice must be declared the same way)."""
        for f in fields:
            known = self._declared.get(f.name)
            if known is not None:
                if known != f:
                    raise ValueError(f"field {f.name!r} declared twice, differently: {known} and {f}")
                continue
            self._declared[f.name] = f
            self._arrays[f.name] = self._allocate(f)
            if f.checkpoint is not None:
                self.keep(f.checkpoint, self._arrays[f.name])

    def keep(self, dataset: str, array: wp.array) -> None:
        """Store ``array`` (one of the state's) in checkpoints under ``dataset``."""
        known = self._checkpoint.get(dataset)
        if known is not None and known is not array:
            raise ValueError(f"checkpoint dataset {dataset!r} has two writers")
        self._checkpoint[dataset] = array

    def _allocate(self, f: Field) -> wp.array:
        st = self._state
        dtype = st.scalar if f.dtype == SCALAR else wp.int32
        shape = st.count if f.columns == 0 else (st.count, f.columns)
        if f.fill == 0.0:
            return wp.zeros(shape, dtype=dtype, device=st.device)
        return wp.full(shape, dtype(f.fill), dtype=dtype, device=st.device)

    def get(self, name: str) -> wp.array | None:
        return self._arrays.get(name)

    def __getattr__(self, name: str) -> wp.array:
        arrays = self.__dict__.get("_arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(f"no field {name!r} in this run (declared: {', '.join(sorted(arrays)) or 'none'})")

    def __contains__(self, name: str) -> bool:
        return name in self._arrays

    def names(self) -> list[str]:
        return list(self._arrays)

    def checkpoint_arrays(self) -> dict[str, wp.array]:
        """dataset name -> device array of everything a resumed run needs beyond Y, F, h, mass."""
        return dict(self._checkpoint)


def hydro_fields(scheme) -> list[Field]:
    """The fields the hydrodynamic passes of ``scheme`` read or write (force_model.ForceModel).

    div_v_old: div v of the previous step, the Cullen & Dehnen switch's and the gradient pass's.
    balsara / gradient_limiter: the gradient pass writes them (2-D/3-D); without it (1-D) they
    are identically 1 where the scheme reads them. div_v: the force loop's div v_i (a switch;
    individual steps predict h from the last one). reach: per-particle neighbour reach.
    iterations: the h solver's count. Individual time steps: halo (the inactive neighbours of
    active particles, pairwise kicks) and step_done (the step each particle finished at a
    substep) and, with the limiter, the force pass's pair list (kernels/pairs/pair_list.py: not
    checkpointed, each substep's force pass rewrites it before the limiter reads it). With
    adaptive h in 2-D/3-D the density pass lists its first trial's candidates in the same rows
    (kernels/pairs/density.py; rewritten by every density pass before its later trials read them)."""
    individual, gradients = scheme.individual, scheme.velocity_gradients
    switch = scheme.switch != 0
    out = []
    if switch or gradients:
        out.append(Field("div_v_old", checkpoint="VelocityDivergence"))
    if gradients or scheme.balsara:
        balsara_checkpoint = "BalsaraFactor" if individual and gradients else None
        out.append(Field("balsara", 0.0 if gradients else 1.0, checkpoint=balsara_checkpoint))
    if gradients or switch:
        limiter_checkpoint = "VelocityGradientLimiter" if individual and gradients else None
        out.append(Field("gradient_limiter", 0.0 if gradients else 1.0, checkpoint=limiter_checkpoint))
    if switch or individual:
        out.append(Field("div_v", checkpoint="LastVelocityDivergence" if individual else None))
    if scheme.reach:
        out.append(Field("reach"))
    if scheme.adaptive_h:
        out.append(Field("iterations", dtype=INT))
    if individual:
        out.append(Field("halo"))
        out.append(Field("step_done"))
    if scheme.pair_list or scheme.density_list:  # the two lists share the rows (both PAIR_LIST_CAPACITY)
        out.append(Field("pair_list", dtype=INT, columns=max(scheme.pair_list, scheme.density_list)))
    if scheme.pair_list:
        out.append(Field("pair_count", dtype=INT))
    return out
