"""The hydrodynamics scheme of a scene: every discrete choice of the force evaluation, frozen.

:class:`HydroScheme` is built once from a run's typed parameters (``HydroScheme.from_params``)
and is what the force model (model/force_model.py) reads its options from; values come from the resolved
scene, whose defaults the schema (scene.py) fills, so no default is repeated here. Continuous parameters
(gamma, alpha, beta, eta, ...) are not part of the scheme: they are launch arguments. The box
(period and box_lo, one value per axis; period 0 = open axis) is recorded here too; the kernels
generated for a scheme depend only on whether the box is periodic, so boxes of every size and
shape share them.

Smoothing kernels: the id is the kernels' (kernels/smoothing.py) number for the kernel, the
support its radius in units of h.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class NamedOption(IntEnum):
    """An option code of a scene key: its members are the key's choices, upper-cased, so that
    code compares ``switch is ViscositySwitchKind.CULLEN_DEHNEN`` instead of ``switch == 2`` or
    a string. The codes are what the kernels are generated for (``wp.static``)."""

    @classmethod
    def named(cls, name: str) -> NamedOption:
        """The member for a scene key's choice (``"cullen_dehnen"`` -> CULLEN_DEHNEN)."""
        return cls[name.upper()]

    @classmethod
    def choices(cls) -> dict:
        """choice name -> member (the scene key's allowed values)."""
        return {m.name.lower(): m for m in cls}


class ViscosityForm(NamedOption):
    """``hydro.viscosity.form``: Monaghan's Pi_ij (eqs. 10-12) or the signal-velocity form."""

    MONAGHAN = 0
    SIGNAL_VELOCITY = 1


class ViscositySwitchKind(NamedOption):
    """``hydro.viscosity.switch``: constant alpha, Morris & Monaghan (1997), Cullen & Dehnen (2010)."""

    NONE = 0
    MORRIS_MONAGHAN = 1
    CULLEN_DEHNEN = 2


class ConductivitySignal(NamedOption):
    """``hydro.conductivity.signal``: the conductivity's signal speed from the pressure or the velocity."""

    PRESSURE = 0
    VELOCITY = 1


class SmoothingMode(NamedOption):
    """``hydro.smoothing.mode``: constant h, or adaptive h = eta (m/rho)^(1/d) with grad-h terms."""

    CONSTANT = 0
    ADAPTIVE = 1


class TimeSteps(NamedOption):
    """``integrator.timesteps``: one dt for all, or individual power-of-two time bins (timesteps.py)."""

    GLOBAL = 0
    INDIVIDUAL = 1


class GravitySteps(NamedOption):
    """``integrator.gravity_steps`` of individual time steps (timesteps.py, "Gravity")."""

    BLOCK = 0
    SPLIT = 1
    PARTICLE = 2


class HydroKicks(NamedOption):
    """``integrator.hydro_kicks`` of individual time steps: each particle's own, or pairwise."""

    PARTICLE = 0
    PAIRWISE = 1


#: name -> (kernel id in kernels/smoothing.py, support radius / h)
SMOOTHING_KERNELS = {
    "cubic_spline": (0, 2.0),
    "quintic_spline": (1, 3.0),
    "wendland_c2": (2, 2.0),
    "wendland_c4": (3, 2.0),
}
#: individual time steps with the limiter: the force pass lists the pairs of each active particle,
#: up to this many (kernels/pairs/pair_list.py), and the limiter walks the list instead of the
#: grid; a particle with more pairs falls back to the grid. Measured with individual steps: the
#: Evrard sphere at 10 000 particles (t = 0 .. 0.1) has 60 pairs per update on average, at most 83;
#: the 2 x 3000 collision (t = 0 .. 1000 s) 73, at most 92
PAIR_LIST_CAPACITY = 128
#: With adaptive h (2-D/3-D, global or individual steps) the density pass's first Newton trial
#: lists, in rows of the same capacity (the same rows where the limiter has a pair list), the
#: candidates within this factor of its support; the later trials and the final pass of that
#: particle walk the list while their support stays inside it (kernels/pairs/density.py).
#: Measured, the solved h against the predicted one it starts from: on the Evrard collapse
#: (10 000 asked for, 60 blocks) 99 % within 1.5 %, 0.2 % beyond 2 %; on the 2 x 3000
#: collision all within 3e-5. A larger margin lists more candidates than the walks save.
DENSITY_LIST_MARGIN = 1.02

VISCOSITY_FORMS = ViscosityForm.choices()
VISCOSITY_SWITCHES = ViscositySwitchKind.choices()
CONDUCTIVITY_SIGNALS = ConductivitySignal.choices()


def support_radius_factor(kernel_name: str) -> float:
    """Support radius of a smoothing kernel in units of h (3 for the quintic spline, else 2)."""
    return SMOOTHING_KERNELS[kernel_name][1]


@dataclass(frozen=True)
class HydroScheme:
    """Discrete options of one scene's force evaluation (see the module docstring)."""

    dimension: int
    kernel: int  # smoothing kernel id
    support: float  # support radius / h
    adaptive_h: bool  # h = eta (m/rho)^(1/d) with grad-h terms; else constant h
    fast_h: bool  # adaptive h: a converged h keeps the rho, Omega of its own pass
    viscosity_form: ViscosityForm
    switch: ViscositySwitchKind  # NONE: constant alpha
    balsara: bool
    conductivity: bool  # artificial conductivity (Price 2008)
    conductivity_signal: ConductivitySignal
    period: tuple  # the periodic box's length along x, y, z (0: that axis is open)
    box_lo: tuple  # the box's lower corner (x, y, z)
    velocity_gradients: bool  # a gradient pass before the forces (Balsara, Cullen & Dehnen; 2-D/3-D)
    reach: bool  # per-particle neighbour reach instead of h_max
    levels: int  # h-level grids (2-D/3-D adaptive h; 0: none)
    marks: bool  # the density pass marks the reach (2-D/3-D adaptive h)
    zeta: bool  # the density pass sums the adaptive-softening zeta (self-gravity, adaptive h and softening)
    individual: bool  # individual time steps: the pair kernels evaluate only the active particles
    pair_kicks: bool = False  # individual time steps with pairwise hydrodynamic kicks (kernels/pairs/pair_kicks.py)
    pair_list: int = 0  # capacity of the force pass's pair list for the limiter (kernels/pairs/pair_list.py); 0: none
    density_list: int = 0  # capacity of the density pass's candidate list (kernels/pairs/density.py); 0: none

    @property
    def periodic(self) -> bool:
        """Whether any axis is periodic (separations are then minimum images, positions wrapped)."""
        return any(p > 0.0 for p in self.period)

    @classmethod
    def from_params(
        cls,
        params,
        particle_count: int,
        dimension: int,
        reach: bool = True,
        levels: int = 5,
        levels_above: int = 500,
        box=None,
        individual_marks: bool = True,
        density_lists: bool = True,
    ) -> HydroScheme:
        """The scheme of a run (``params``: params.Params) for ``particle_count`` particles in
        ``dimension`` dimensions (the particles', which tests may choose apart from the scene's).
        ``box`` = (box_lo, period), two 3-tuples, replaces the initial conditions' periodic box
        (``periodic_box``). ``reach``, ``levels`` and ``levels_above`` are the force model's
        neighbour-search policy (force_model.ForceModel): with adaptive h the per-particle reach is
        used if ``reach`` (2-D/3-D: from ``levels_above`` particles on, with ``levels`` h-level
        grids); ``individual_marks``: with individual time steps the reach comes from marks too
        (the active particles' density passes and the inactive particles' marks pass,
        kernels/pairs/reach_marks.py), else it is h_max; ``density_lists``: the adaptive-h
        density pass (2-D/3-D) walks a list of its first trial's candidates in its later trials.
        They change the cost, never the pairs summed or their order."""
        hydro, visc = params.hydro, params.hydro.viscosity
        kernel, support = SMOOTHING_KERNELS[hydro.kernel]
        switch = ViscositySwitchKind.named(visc.switch)
        cond = hydro.conductivity
        smoothing = hydro.smoothing
        adaptive = SmoothingMode.named(smoothing.mode) is SmoothingMode.ADAPTIVE
        if box is None:
            box_lo, period = params.initial.periodic_box()
        else:
            box_lo, period = tuple(map(float, box[0])), tuple(map(float, box[1]))
        integ = params.integrator
        individual = TimeSteps.named(integ.timesteps) is TimeSteps.INDIVIDUAL
        reach = bool(reach and adaptive and (dimension == 1 or particle_count >= levels_above))
        return cls(
            dimension=dimension,
            kernel=kernel,
            support=support,
            adaptive_h=adaptive,
            fast_h=adaptive and bool(smoothing.fast),
            viscosity_form=ViscosityForm.named(visc.form),
            switch=switch,
            balsara=bool(visc.balsara),
            conductivity=cond is not None,
            conductivity_signal=(
                ConductivitySignal.PRESSURE if cond is None else ConductivitySignal.named(cond.signal)
            ),
            period=period,
            box_lo=box_lo,
            # div v and v_signal come from the force loop; the Balsara factor and the Cullen &
            # Dehnen limiter need a velocity-gradient pass before it, in 2-D and 3-D only (both
            # are identically 1 in 1-D)
            velocity_gradients=(bool(visc.balsara) or switch is ViscositySwitchKind.CULLEN_DEHNEN) and dimension > 1,
            reach=reach,
            levels=levels if reach and dimension > 1 else 0,
            # the reach marks come from the density passes; with individual time steps only the
            # active particles run one, and the inactive ones mark their active neighbours in a
            # pass of their own (kernels/pairs/reach_marks.py); without individual_marks the
            # reach is h_max there (the h levels still keep the queries of small-h particles small)
            marks=reach and dimension > 1 and (individual_marks or not individual),
            zeta=params.gravity is not None and adaptive and params.gravity.softening == "adaptive",
            individual=individual,
            pair_kicks=individual and HydroKicks.named(integ.hydro_kicks) is HydroKicks.PAIRWISE,
            pair_list=PAIR_LIST_CAPACITY if individual and integ.limiter else 0,
            density_list=PAIR_LIST_CAPACITY if adaptive and density_lists and dimension > 1 else 0,
        )
