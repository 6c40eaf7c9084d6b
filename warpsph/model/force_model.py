"""The right-hand side F = dY/dt of a run, assembled from only the terms its parameters want.

``ForceModel.rhs`` is the one place where the order of a force evaluation is written:

    positions -> hash grid (+ its cell-ordered copy, neighbours.py)
              -> density (and h, if adaptive; with it the neighbour-reach marks and, for
                 self-gravity, the adaptive-softening zeta) -> equation of state
              -> [reach and h-level grids, if adaptive h in 2-D/3-D; with individual time
                 steps the inactive particles' reach marks first (kernels/pairs/reach_marks.py)]
              -> [velocity gradients, if the Cullen & Dehnen switch or the Balsara factor is on, 2-D/3-D]
              -> pressure + viscosity (+ conductivity) forces, de/dt
              -> for each term (terms/): its contribution to F (self-gravity)

The pair kernels are generated for the scene's HydroScheme (kernels/pairs, SchemeKernels below)
and split over host threads on a CPU (parallel.py); everything else is one launch.

Once per step, after the step's last evaluation, ``end_of_step`` runs each term's update (the
switch's alpha_i, the periodic wrap; device launches inside the captured step).

Built once from the run's typed parameters (params.Params; the model never sees the scene
dict): the HydroScheme, the per-particle fields the scheme's options and the terms declare
(``model.fields``, fields.py; integrators and checkpoints read them there), and the terms the
registry (terms/registry.py) finds wanted, in their end-of-step order. A new term is a file in
terms/ and its registry entry; nothing here changes.

Gravity code is neither compiled nor launched for a scene without a ``gravity`` section: its
registry entry is lazy (the gravity modules are imported only when that section is present),
and the density kernel sums zeta only when the scheme has self-gravity with adaptive h.
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from warpsph.config.params import Params
from warpsph.config.scheme import HydroScheme
from warpsph.config.units import Units
from warpsph.kernels import hydro, pairs
from warpsph.kernels import reduce as reduce_kernels
from warpsph.model.fields import Fields, hydro_fields
from warpsph.model.grid_cell import cheapest_cell_h
from warpsph.model.neighbours import LevelGrids, NeighbourGrid
from warpsph.model.parallel import Launcher, pair_candidates
from warpsph.model.reduction import Reducer
from warpsph.model.state import ParticleState
from warpsph.terms import Term, TermSetup, wanted_terms


class SchemeKernels:
    """The pair kernels of one scheme and precision (kernels/pairs: generated, cached per scheme)."""

    def __init__(self, scheme: HydroScheme, scalar):
        if scheme.adaptive_h:
            self.density = pairs.density_adaptive_h_kernel(scheme, scalar)
        else:
            self.density = pairs.density_fixed_h_kernel(scheme, scalar)
        self.gradients = pairs.velocity_gradients_kernel(scheme, scalar) if scheme.velocity_gradients else None
        self.forces = pairs.forces_kernel(scheme, scalar)
        # individual time steps with marks: the inactive particles' marks (reach_marks.py)
        self.reach_marks = pairs.reach_marks_kernel(scheme, scalar) if scheme.individual and scheme.marks else None

    def all(self) -> list:
        return [k for k in (self.density, self.gradients, self.reach_marks, self.forces) if k is not None]


class ForceModel:
    """Hydrodynamics and the wanted terms (self-gravity, ...) for one run on one device."""

    #: adaptive h: bound each particle's pair-loop query by its neighbour reach (1-D: bins of
    #: max h, kernels/hydro.neighbour_reach; 2-D/3-D: the density pass's marks, reach_combine,
    #: with the h-level grids) instead of the global h_max; the pairs summed are unchanged
    REACH = True
    #: 2-D/3-D adaptive h: the hash-grid cell is the support of this quantile of h (measured on
    #: the 2 x 50 000 collision, benchmarks/bench_gravity.py --step; see the README)
    CELL_QUANTILE = 0.5
    #: (with individual time steps the cell is the quantile of h that minimises the first
    #: queries' modelled cost: grid_cell.cheapest_cell_h)
    #: 2-D/3-D adaptive h: h levels (factors of 2 from the cell's h; the last is open-ended)
    LEVELS = 5
    #: ... from this many particles on; below, the reach marks and the level grids' builds cost
    #: more than they save (measured on a planet: 22 % slower at 150 particles, 11 % faster at
    #: 1000), and the force loop queries out to 2 h_max
    LEVELS_ABOVE = 500
    #: individual time steps: the reach from marks (the active particles' density passes and the
    #: inactive particles' marks pass) instead of h_max; the pairs summed are unchanged
    INDIVIDUAL_MARKS = True
    #: adaptive h (2-D/3-D): the density pass's later Newton trials walk the candidates its
    #: first trial listed (kernels/pairs/density.py); the sums are unchanged
    DENSITY_LISTS = True

    def __init__(self, params: Params, state: ParticleState, internal: dict | None = None, units: Units | None = None):
        """``params``: the run's typed parameters (params.Params); ``internal``: what the initial
        conditions set in internal units (``G``, ``periodic_box``), overriding the scene's;
        ``units``: the run's internal units in scene units (default: the scene's own)."""
        self.state = state
        self.device = state.device
        s = state.scalar
        n = state.count
        box = (internal or {}).get("periodic_box")  # (box_lo, period) of the initial conditions, if they set one
        scheme = self.scheme = HydroScheme.from_params(
            params,
            n,
            state.dimension,
            reach=self.REACH,
            levels=self.LEVELS,
            levels_above=self.LEVELS_ABOVE,
            box=box,
            individual_marks=self.INDIVIDUAL_MARKS,
            density_lists=self.DENSITY_LISTS,
        )
        gas, hydro_cfg = params.gas, params.hydro
        visc = hydro_cfg.viscosity
        self.gamma = s(gas.gamma)
        self.alpha = s(visc.alpha)
        self.beta = s(visc.beta)
        self.visc_eps = s(visc.epsilon)
        # The report's sound speed sqrt((gamma-1)e) is the adiabatic one divided by sqrt(gamma).
        self.visc_c_factor = s(1.0 / math.sqrt(gas.gamma) if visc.sound_speed == "report" else 1.0)
        cond = hydro_cfg.conductivity
        self.alpha_u = s(0.0 if cond is None else cond.alpha_u)
        candidates = pair_candidates(params, state.count, state.dimension)
        self.launcher = Launcher(self.device, state.count, candidates=candidates)
        # the per-particle fields of the scheme's options and of its terms (fields.py), then the
        # terms beyond the hydro pair loops, in the order of their end-of-step updates (terms/)
        fields = self.fields = Fields(state)
        fields.declare(*hydro_fields(scheme))
        term_classes = wanted_terms(params, scheme)
        for cls in term_classes:
            fields.declare(*cls.fields(params, scheme))
        self.bin_h, self.bin_count, self.bin_cell, self._bins_version = None, 1, 1.0, None
        if scheme.adaptive_h:
            smoothing = hydro_cfg.smoothing
            self.eta = s(smoothing.eta)
            self.h_tolerance = s(smoothing.tolerance)
            self.h_iterations = int(smoothing.max_iterations)
        integ = params.integrator
        self.c_courant = s(integ.courant)
        self.c_force = s(integ.force_factor)
        # 2-D/3-D adaptive h: one row of reach marks per thread part (see _reach_launches)
        self.reach_parts = wp.zeros((self.launcher.parts, n), dtype=s, device=self.device) if scheme.marks else None
        self.reach_parts_flat = self.reach_parts.flatten() if scheme.marks else None
        self.reducer = Reducer(state.count, s, self.device)
        self.h_max_slot = Reducer.SLOTS.index("h_max")
        # 2-D/3-D adaptive h: grouped grids per h level, for the neighbours of larger h
        self.grid = NeighbourGrid(
            state.count,
            state.dimension,
            self.device,
            s,
            levels=scheme.levels,
            support=scheme.support,
            points=state.points,
            h=state.smoothing_length,
            active_grids=scheme.individual and scheme.marks,
        )
        self.kernels = SchemeKernels(scheme, s)
        self._nb, self._nb_version, self._context_cache, self._marks_cache = None, None, {}, {}
        setup = TermSetup(
            params, scheme, state, fields, self.launcher, self.grid, dict(internal or {}), units or Units()
        )
        terms = [cls.build(setup) for cls in term_classes]
        for term in terms:
            for name, array in term.checkpoint_state().items():
                fields.keep(name, array)
        #: the self-gravity term (None without gravity): individual steps evaluate it per block
        self.gravity = next((t for t in terms if t.name == "gravity"), None)
        self.use_terms(terms)
        self.refit_grid()

    def use_terms(self, terms) -> None:
        """Evaluate these terms from now on (in this order): the wanted ones at construction;
        tests and benchmarks take one out (hydro alone). Captured steps must be recaptured."""
        self.terms = tuple(terms)
        # what rhs calls after the hydro forces: every term that adds to F, or those that are
        # not long-range (rhs(..., gravity=False)); terms that only act once per step are left out
        adds = [t for t in self.terms if type(t).accumulate is not Term.accumulate]
        self._accumulate_all = tuple(adds)
        self._accumulate_short = tuple(t for t in adds if not t.long_range)

    # ------------------------------------------------------------------ set-up and bookkeeping

    def refit_grid(self) -> None:
        """Fit the grid to the current extent and h_max (host copy: call at outputs only)."""
        h = self.state.smoothing_length.numpy()
        positions = self.state.Y.numpy()[:, :3].astype(np.float64)
        h_max = float(np.max(h))
        self.h_max_host = h_max
        self.reducer.max(self.state.smoothing_length, "h_max")
        # Any cell size is correct (a query spans as many cells as its radius needs); it only sets
        # the cost. With one h (or h within a small factor) the support, 2 h_max for the cubic
        # spline, is the sweet spot. Where h varies by a large factor (planets: 10x from core to
        # surface) cells sized to h_max would make the many small-h particles scan thousands of
        # candidates; with the reach bound (adaptive h) the pair loops query only as far as the
        # particles around them reach, so the cell follows a typical h instead:
        # the median in a periodic box, the CELL_QUANTILE of h in 2-D and 3-D (with individual
        # steps the cheapest quantile by grid_cell.py's cost model, from each particle's reach).
        scheme = self.scheme
        if scheme.periodic:
            h_cell = float(np.median(h))
        elif scheme.reach and scheme.dimension > 1 and not scheme.individual:
            h_cell = float(np.quantile(h, self.CELL_QUANTILE))
        elif scheme.reach and scheme.dimension > 1:  # individual steps (grid_cell.py)
            reach = None  # without marks the first queries reach h_max
            if scheme.marks:
                # the reach of the last evaluation (at an output every particle was active; before
                # the first one the reach is 0 and h stands in for it)
                reach = np.maximum(self.fields.reach.numpy().astype(np.float64), h)
            h_cell = cheapest_cell_h(
                h, scheme.levels, LevelGrids.factor, float(self.eta), scheme.support, scheme.dimension, reach
            )
        else:
            h_cell = h_max
        self.grid.fit(positions, scheme.support * h_cell, period=scheme.period)
        self.grid_arrays()

    def grid_arrays(self) -> None:
        """(Re)allocate what belongs to a grid (call after the grid is fitted or restored).

        1-D: the reach bound's bins are about one support radius of h_max wide (a particle then
        looks at about three of them); they change only with the grid, whose version the captured
        step graphs are keyed on. 2-D/3-D: nothing (the reach comes from the density pass's
        marks; the level grids belong to the NeighbourGrid)."""
        scheme = self.scheme
        if not scheme.reach or self._bins_version == self.grid.version:
            return
        self._bins_version = self.grid.version
        s = self.state.scalar
        if scheme.dimension > 1:
            return
        span = self.grid.dims[0] * self.grid.cell_size  # the box (periodic) or the grid's extent
        width = max(scheme.support * self.h_max_host, self.grid.cell_size)
        self.bin_count = max(1, int(math.floor(span / width)))
        self.bin_cell = span / self.bin_count if scheme.periodic else width
        self.bin_h = wp.zeros(self.bin_count, dtype=s, device=self.device)

    def _reach_launches(self, Y: wp.array, marked: bool = True) -> None:
        """reach_i >= max h_j over the particles j that can interact with i (adaptive h): the
        force loop then queries support reach_i instead of support h_max. ``marked``: the
        density pass just ran (2-D/3-D: its marks are there); else the reach is h_max."""
        st, dev, n, s = self.state, self.device, self.state.count, self.state.scalar
        scheme, reach = self.scheme, self.fields.reach
        if scheme.dimension > 1 and not (scheme.marks and marked):
            # no marks: individual time steps without them, or no density pass (pairs_at)
            wp.launch(hydro.fill_from_slot, dim=n, inputs=[reach, self.reducer.slots, self.h_max_slot], device=dev)
            return
        if scheme.dimension > 1:
            if self.kernels.reach_marks is not None:
                self._inactive_marks_launches(Y)
            # the density passes marked every particle with the h of each support containing it
            wp.launch(
                hydro.reach_combine,
                dim=n,
                inputs=[st.smoothing_length, self.reach_parts, self.reach_parts.shape[0]],
                outputs=[reach],
                device=dev,
            )
            return
        # 1-D: the bins' max h on one thread (an atomic max into shared bins: Warp's CPU
        # atomics are not atomic across host threads), then the reach of each particle
        wp.launch(hydro.fill_values, dim=self.bin_count, inputs=[self.bin_h, s(0.0)], device=dev)
        wp.launch(
            hydro.bin_max_h,
            dim=n,
            inputs=[st.points, st.smoothing_length, s(1.0 / self.bin_cell), self.bin_count],
            outputs=[self.bin_h],
            device=dev,
        )
        with self.launcher.rows():
            self.launcher.row_launch(
                hydro.neighbour_reach,
                inputs=[
                    st.points,
                    st.smoothing_length,
                    self.reducer.slots,
                    self.h_max_slot,
                    s(self.bin_cell),
                    self.bin_count,
                    s(scheme.support),
                    self.bin_h,
                ],
                outputs=[reach],
            )

    def _inactive_marks_launches(self, Y: wp.array) -> None:
        """Individual time steps: the inactive particles mark the active ones in their supports
        (kernels/pairs/reach_marks.py), from the active particles' grids of each h level."""
        st, dev, n, lv = self.state, self.device, self.state.count, self.grid.levels
        wp.launch(hydro.active_groups, dim=n, inputs=[st.active], outputs=[lv.active_groups], device=dev)
        lv.build_active(st.points)
        key = Y.ptr
        ctx = self._marks_cache.get(key)
        if ctx is None:
            ctx = self._marks_cache[key] = pairs.fill(
                pairs.reach_marks_context(st.scalar),
                p=self.pair_contexts(Y)[0].p,
                reach_parts=self.reach_parts,
                active_grids=lv.active_ids,
            )
        nb, kernel = self.neighbour_struct(), self.kernels.reach_marks
        self.launcher.split(
            "reach_marks",
            lambda part, parts, dim: wp.launch(kernel, dim=dim, inputs=[part, parts, n, nb, ctx], device=dev),
        )

    # ------------------------------------------------------------------ the right-hand side

    def neighbour_struct(self):
        """The neighbour-search struct of the current grid (rebuilt when the grid is reallocated:
        the grid ids are fields of it)."""
        if self._nb_version == self.grid.version:
            return self._nb
        g, s = self.grid, self.state.scalar
        nb = pairs.neighbours(s)()
        nb.grid = g.sorted_id
        nb.plain_grid = g.id
        nb.order = g.order
        nb.sorted_points = g.sorted_points
        nb.sorted_h = g.sorted_h
        nb.periods = self.state.vector(*self.scheme.period)
        nb.reduced = self.reducer.slots
        nb.h_max_slot = self.h_max_slot
        nb.cell_width_inv = s(1.0 / g.cell_size)
        nb.min_dim = min([int(d) for d in g.dims if int(d) > 1], default=1 << 30)
        if self.scheme.reach:
            nb.reach = self.fields.reach
        if self.scheme.levels:
            nb.level_grids, nb.level_cap, nb.level_of = g.levels.ids, g.levels.caps, g.levels.groups
        self._nb, self._nb_version = nb, g.version
        return nb

    def pair_contexts(self, Y: wp.array):
        """The pair kernels' structs for state rows Y (one set per Y buffer: the integrators
        evaluate at a few fixed buffers)."""
        key = Y.ptr
        found = self._context_cache.get(key)
        if found is not None:
            return found
        st, s, fill, f = self.state, self.state.scalar, pairs.fill, self.fields
        p = fill(
            pairs.particles(s),
            points=st.points,
            Y=Y,
            mass=st.mass,
            h=st.smoothing_length,
            density=st.density,
            pressure=st.pressure,
            p_over_rho2=st.p_over_rho2,
            sound_speed=st.sound_speed,
            omega=st.omega,
            active=st.active,
        )
        solve = {}
        if self.scheme.adaptive_h:
            solve = dict(
                eta=self.eta,
                h_min=s(0.0),
                h_max_allowed=s(1.0e30),
                tolerance=self.h_tolerance,
                max_iterations=self.h_iterations,
                iterations=f.iterations,
            )
        dens = fill(
            pairs.density_context(s),
            p=p,
            reach_parts=self.reach_parts,
            zeta=f.get("zeta"),
            pair_list=f.get("pair_list") if self.scheme.density_list else None,
            **solve,
        )
        force = fill(
            pairs.force_context(s),
            p=p,
            alpha=self.alpha,
            beta=self.beta,
            visc_eps=self.visc_eps,
            visc_c_factor=self.visc_c_factor,
            alpha_u=self.alpha_u,
            viscous_phi_max=st.viscous_phi_max,
            alpha_particle=f.get("alpha"),
            div_v=f.get("div_v"),
            v_signal=f.get("v_signal"),
            halo=f.get("halo"),
            pair_list=f.get("pair_list"),
            pair_count=f.get("pair_count"),
            balsara=f.balsara if self.scheme.balsara else None,
        )
        grad = None
        if self.scheme.velocity_gradients:
            grad = fill(
                pairs.gradient_context(s), p=p, div_old=f.div_v_old, balsara=f.balsara, limiter=f.gradient_limiter
            )
        found = self._context_cache[key] = (dens, force, grad)
        return found

    def rhs(self, Y: wp.array, F: wp.array, gravity: bool = True) -> None:
        """F = dY/dt at state Y (device arrays; Y and F shaped (N, 7)). No host copies.
        ``gravity=False`` leaves self-gravity out of F (individual steps evaluate it once per
        block, with :meth:`add_gravity`)."""
        st, dev, n = self.state, self.device, self.state.count
        kernels = self.kernels
        self._grid_at(Y)
        nb = self.neighbour_struct()
        dens, force, grad = self.pair_contexts(Y)
        split = self.launcher.split
        if self.scheme.marks:
            wp.launch(
                hydro.fill_values,
                dim=self.reach_parts_flat.shape[0],
                inputs=[self.reach_parts_flat, st.scalar(0.0)],
                device=dev,
            )
        split(
            "density",
            lambda part, parts, dim: wp.launch(kernels.density, dim=dim, inputs=[part, parts, n, nb, dens], device=dev),
        )
        self._after_density(Y)
        if self.scheme.velocity_gradients:
            split(
                "gradients",
                lambda part, parts, dim: wp.launch(
                    kernels.gradients, dim=dim, inputs=[part, parts, n, nb, grad], device=dev
                ),
            )
        if force.F is not F:
            force.F = F
        split(
            "forces",
            lambda part, parts, dim: wp.launch(kernels.forces, dim=dim, inputs=[part, parts, n, nb, force], device=dev),
        )
        for term in self._accumulate_all if gravity else self._accumulate_short:
            term.accumulate(F)

    def _after_density(self, Y: wp.array, marked: bool = True) -> None:
        """What the force loop needs once h and density are known: h_max, the equation of state,
        the reach and the h-level grids (``marked``: the density pass just ran, _reach_launches)."""
        st, dev, n = self.state, self.device, self.state.count
        # on one thread: split, these two short launches would save less than the hand-off costs
        if self.scheme.adaptive_h:
            self.reducer.max(st.smoothing_length, "h_max")
        wp.launch(
            hydro.ideal_gas_eos,
            dim=n,
            inputs=[Y, st.density, self.gamma],
            outputs=[st.pressure, st.sound_speed, st.p_over_rho2],
            device=dev,
        )
        lv = self.grid.levels
        if self.scheme.levels:  # each particle's h level (the inactive marks pass reads it)
            wp.launch(
                hydro.h_levels,
                dim=n,
                inputs=[st.smoothing_length, lv.caps, self.scheme.levels],
                outputs=[lv.groups],
                device=dev,
            )
        if self.scheme.reach:
            self._reach_launches(Y, marked)
        self.grid.sort_h(st.smoothing_length)
        if self.scheme.levels:
            lv.build(st.points)

    def pairs_at(self, Y: wp.array) -> None:
        """The neighbour grids and equation of state of state Y at the current h and density, with
        no density or force pass: what a pair pass over a synchronised state needs (the pair kicks
        at a block's start, timesteps.py), the same whether the state was just evaluated or read
        from a checkpoint."""
        self._grid_at(Y)
        self._after_density(Y, marked=False)

    def _grid_at(self, Y: wp.array) -> None:
        """The positions of state Y into the points array and the hash grid built from them."""
        self.launcher.row_launch(hydro.positions_from_state, inputs=[Y, self.state.points])
        self.grid.build(self.state.points)

    def add_gravity(self, G: wp.array) -> None:
        """G[:, 3:6] += the gravitational acceleration of the active particles at the positions
        and h of the last rhs() (which must have run with the same active set): the long-range
        terms that rhs(..., gravity=False) left out."""
        for term in self._accumulate_all:
            if term.long_range:
                term.accumulate(G)

    # ------------------------------------------------------------------ once per step

    def end_of_step(self, Y: wp.array, dt: wp.array) -> None:
        """After a step's last evaluation (at state Y, step dt[0] on the device): every term's
        once-per-step update (the switch's alpha_i, the periodic wrap). Device launches only."""
        for term in self.terms:
            term.end_of_step(Y, dt)

    def term_energy(self) -> float:
        """Sum of the terms' energies (internal units; self-gravity's potential energy)."""
        return sum(e for e in (term.energy() for term in self.terms) if e is not None)

    # ------------------------------------------------------------------ step limits and checks

    def stable_time_step(self, F: wp.array) -> None:
        """Device min over particles of the CFL and force limits (needs rhs() just before)."""
        st, launcher = self.state, self.launcher
        with launcher.rows():
            launcher.row_launch(
                reduce_kernels.courant_time_step,
                inputs=[
                    st.smoothing_length,
                    st.sound_speed,
                    st.viscous_phi_max,
                    F,
                    self.alpha,
                    self.beta,
                    self.c_courant,
                    self.c_force,
                ],
                outputs=[st.dt_limit],
            )
            launcher.row_reduce(self.reducer, st.dt_limit, reduce_kernels.OP_MIN, "dt")

    def flag_bad_state(self, Y: wp.array) -> None:
        """Device flag: 1 if any particle holds a non-finite or negative-energy state."""
        st, launcher = self.state, self.launcher
        with launcher.rows():
            launcher.row_launch(reduce_kernels.state_flags, inputs=[Y, st.density, st.pressure], outputs=[st.scratch])
            launcher.row_reduce(self.reducer, st.scratch, reduce_kernels.OP_MAX, "bad")
