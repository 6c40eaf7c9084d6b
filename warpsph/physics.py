"""The right-hand side F = dY/dt of a scene, assembled from only the terms the scene declares.

``ForceModel.rhs`` is the one place where the order of a force evaluation is written:

    positions -> hash grid (+ its cell-ordered copy, neighbours.py)
              -> density (and h, if adaptive; with it the neighbour-reach marks and, for
                 self-gravity, the adaptive-softening zeta) -> equation of state
              -> [reach and h-level grids, if adaptive h in 2-D/3-D]
              -> [velocity gradients, if the Cullen & Dehnen switch or the Balsara factor is on, 2-D/3-D]
              -> pressure + viscosity (+ conductivity) forces, de/dt
              -> for each term (terms.py): its contribution to F (self-gravity)

The pair kernels are generated for the scene's HydroScheme (kernels/pairs, SchemeKernels below)
and split over host threads on a CPU (parallel.py); everything else is one launch.

Once per step, after the step's last evaluation, ``end_of_step`` runs each term's update (the
switch's alpha_i, the periodic wrap; device launches inside the captured step).

Gravity code is neither compiled nor launched for a scene without a ``gravity`` section: the
gravity kernel modules are imported only when that section is present, and the density kernel
sums zeta only when the scheme has self-gravity with adaptive h.
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from .kernels import hydro, pairs
from .kernels import reduce as reduce_kernels
from .neighbours import NeighbourGrid
from .parallel import Launcher, pair_candidates
from .reduction import Reducer
from .scheme import HydroScheme, ViscositySwitchKind
from .terms import PeriodicBox, ViscositySwitch
from .state import ParticleState


class SchemeKernels:
    """The pair kernels of one scheme and precision (kernels/pairs: generated, cached per scheme)."""

    def __init__(self, scheme: HydroScheme, scalar):
        if scheme.adaptive_h:
            self.density = pairs.density_adaptive_h_kernel(scheme, scalar)
        else:
            self.density = pairs.density_fixed_h_kernel(scheme, scalar)
        self.gradients = pairs.velocity_gradients_kernel(scheme, scalar) if scheme.velocity_gradients else None
        self.forces = pairs.forces_kernel(scheme, scalar)

    def all(self) -> list:
        return [k for k in (self.density, self.gradients, self.forces) if k is not None]


class ForceModel:
    """Hydrodynamics (+ optional self-gravity) for one scene on one device."""

    #: adaptive h: bound each particle's pair-loop query by its neighbour reach (1-D: bins of
    #: max h, kernels/hydro.neighbour_reach; 2-D/3-D: the density pass's marks, reach_combine,
    #: with the h-level grids) instead of the global h_max; the pairs summed are unchanged
    REACH = True
    #: 2-D/3-D adaptive h: the hash-grid cell is the support of this quantile of h (measured on
    #: the 2 x 50 000 collision, benchmarks/bench_gravity.py --step; see the README)
    CELL_QUANTILE = 0.5
    #: ... with individual time steps, which have no reach marks (only the active particles run
    #: the density pass): the first query of the force loop then goes out to the cap of i's h
    #: level, so the levels start near the smallest h (the cap is at most 2 h_i)
    CELL_QUANTILE_INDIVIDUAL = 0.02
    #: 2-D/3-D adaptive h: h levels (factors of 2 from the cell's h; the last is open-ended)
    LEVELS = 5
    #: ... from this many particles on; below, the reach marks and the level grids' builds cost
    #: more than they save (measured on a planet: 22 % slower at 150 particles, 11 % faster at
    #: 1000), and the force loop queries out to 2 h_max
    LEVELS_ABOVE = 500

    def __init__(self, scene, state: ParticleState, internal: dict | None = None):
        self.state = state
        self.device = state.device
        self.dim = state.dimension
        s = state.scalar
        n = state.count
        box = (internal or {}).get("periodic_box")  # (box_lo, period) of the initial conditions, if they set one
        scheme = self.scheme = HydroScheme.from_scene(scene, n, state.dimension, reach=self.REACH, levels=self.LEVELS, levels_above=self.LEVELS_ABOVE, box=box)
        gas, hydro_cfg = scene["gas"], scene["hydro"]
        visc = hydro_cfg["viscosity"]
        self.gamma = s(gas["gamma"])
        self.alpha = s(visc["alpha"])
        self.beta = s(visc["beta"])
        self.visc_eps = s(visc["epsilon"])
        # The report's sound speed sqrt((gamma-1)e) is the adiabatic one divided by sqrt(gamma).
        self.visc_c_factor = s(1.0 / math.sqrt(gas["gamma"]) if visc["sound_speed"] == "report" else 1.0)
        self.support = scheme.support  # support radius / h
        self.switch = scheme.switch is not ViscositySwitchKind.NONE  # per-particle alpha_i (terms.ViscositySwitch)
        self.balsara = scheme.balsara
        cond = hydro_cfg["conductivity"]
        self.alpha_u = s(0.0 if cond is None else cond["alpha_u"])
        self.periodic = scheme.periodic
        self.gradients = scheme.velocity_gradients
        # velocity-gradient quantities where the scheme has them (None otherwise: no kernel of
        # the scheme reads them); without the gradient pass (1-D) the Balsara factor and the
        # limiter are identically 1
        ones = lambda: wp.ones(n, dtype=s, device=self.device)  # noqa: E731
        self.div_v_old = state.zeros() if self.switch or self.gradients else None
        self.balsara_factor = state.zeros() if self.gradients else (ones() if self.balsara else None)
        self.limiter = state.zeros() if self.gradients else (ones() if self.switch else None)
        # individual time steps with pairwise kicks: the force pass marks the inactive neighbours
        # of active particles (kernels/pairs/pair_kicks.py)
        self.halo = state.zeros() if scheme.individual else None
        self.launcher = Launcher(self.device, state.count, candidates=pair_candidates(scene, state.count, state.dimension))
        # the terms beyond the hydro pair loops, in the order of their end-of-step updates
        self.terms = []
        self.viscosity_switch = None
        # what the force loop reads and writes for a switch (alpha_i; div v_i, v_signal_i), None without
        self.alpha_particle = self.div_v = self.v_signal = None
        if self.switch:
            self.viscosity_switch = ViscositySwitch(scheme, state, visc, self.div_v_old, self.limiter, self.launcher)
            self.terms.append(self.viscosity_switch)
            # the switch's arrays, read (alpha_i) and written (div v_i, v_signal_i) by the force loop
            self.alpha_particle = self.viscosity_switch.alpha
            self.div_v, self.v_signal = self.viscosity_switch.div_v, self.viscosity_switch.v_signal
        if scheme.individual and not self.switch:
            # div v_i of each particle's last evaluation: individual time steps predict h from it
            # (with a switch, its div v array: the force loop writes it for the active particles)
            self.div_v = state.zeros()
        if self.periodic:
            self.terms.append(PeriodicBox(state, scheme.box_lo, scheme.period, self.launcher))
        smoothing = hydro_cfg["smoothing"]
        self.adaptive_h = scheme.adaptive_h
        self.use_reach = scheme.reach
        self.reach = state.zeros() if self.use_reach else None
        self.bin_h, self.bin_count, self.bin_cell, self._bins_version = None, 1, 1.0, None
        if self.adaptive_h:
            self.eta = s(smoothing["eta"])
            self.h_tolerance = s(smoothing["tolerance"])
            self.h_iterations = int(smoothing["max_iterations"])
            self.iterations = wp.zeros(state.count, dtype=int, device=self.device)
        integ = scene["integrator"]
        self.c_courant = s(integ["courant"])
        self.c_force = s(integ["force_factor"])
        # 2-D/3-D adaptive h: one row of reach marks per thread part (see _reach_launches)
        self.marks = scheme.marks
        self.reach_parts = wp.zeros((self.launcher.parts, n), dtype=s, device=self.device) if self.marks else None
        self.reach_parts_flat = self.reach_parts.flatten() if self.marks else None
        self.reducer = Reducer(state.count, s, self.device)
        self.h_max_slot = Reducer.SLOTS.index("h_max")
        # 2-D/3-D adaptive h: grouped grids per h level, for the neighbours of larger h
        self.levels = scheme.levels
        self.grid = NeighbourGrid(
            state.count, self.dim, self.device, s, levels=self.levels, support=self.support, points=state.points, h=state.smoothing_length
        )
        self.kernels = SchemeKernels(scheme, s)
        self._nb, self._nb_version, self._context_cache = None, None, {}
        self.gravity = None
        if scene["gravity"] is not None:
            from .gravity import SelfGravity  # imported (and compiled) only for scenes with gravity

            G = (internal or {}).get("G", scene["gravity"]["G"])
            # gravity.softening in internal units: "length" is the internal unit of length in scene units
            epsilon = scene["gravity"]["softening"]
            epsilon = None if epsilon == "adaptive" else epsilon / (internal or {}).get("length", 1.0)
            self.gravity = SelfGravity(
                G, state, self.grid, adaptive_h=self.adaptive_h, config=scene["gravity"], launcher=self.launcher,
                zeta_from_density=self.adaptive_h, softening=epsilon,
            )
            self.terms.append(self.gravity)
        # adaptive softening: zeta_i comes from the density pass (its pairs are the density's)
        self.want_zeta = scheme.zeta
        self.zeta = self.gravity.zeta if self.want_zeta else None
        self.refit_grid()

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
        # the median in a periodic box, the CELL_QUANTILE of h in 2-D and 3-D.
        if self.periodic:
            h_cell = float(np.median(h))
        elif self.use_reach and self.dim > 1:
            h_cell = float(np.quantile(h, self.CELL_QUANTILE if self.marks else self.CELL_QUANTILE_INDIVIDUAL))
        else:
            h_cell = h_max
        self.grid.fit(positions, self.support * h_cell, period=self.scheme.period)
        self.grid_arrays()

    def grid_arrays(self) -> None:
        """(Re)allocate what belongs to a grid (call after the grid is fitted or restored).

        1-D: the reach bound's bins are about one support radius of h_max wide (a particle then
        looks at about three of them); they change only with the grid, whose version the captured
        step graphs are keyed on. 2-D/3-D: nothing (the reach comes from the density pass's
        marks; the level grids belong to the NeighbourGrid)."""
        if not self.use_reach or self._bins_version == self.grid.version:
            return
        self._bins_version = self.grid.version
        s = self.state.scalar
        if self.dim > 1:
            return
        span = self.grid.dims[0] * self.grid.cell_size  # the box (periodic) or the grid's extent
        width = max(self.support * self.h_max_host, self.grid.cell_size)
        self.bin_count = max(1, int(math.floor(span / width)))
        self.bin_cell = span / self.bin_count if self.periodic else width
        self.bin_h = wp.zeros(self.bin_count, dtype=s, device=self.device)

    def _reach_launches(self) -> None:
        """reach_i >= max h_j over the particles j that can interact with i (adaptive h): the
        force loop then queries support reach_i instead of support h_max."""
        st, dev, n, s = self.state, self.device, self.state.count, self.state.scalar
        if self.dim > 1 and not self.marks:
            # individual time steps: only the active particles' density passes ran (no marks)
            wp.launch(hydro.fill_from_slot, dim=n, inputs=[self.reach, self.reducer.slots, self.h_max_slot], device=dev)
            return
        if self.dim > 1:
            # the density passes marked every particle with the h of each support containing it
            wp.launch(hydro.reach_combine, dim=n, inputs=[st.smoothing_length, self.reach_parts, self.reach_parts.shape[0]], outputs=[self.reach], device=dev)
            return
        # 1-D: the bins' max h on one thread (an atomic max into shared bins: Warp's CPU
        # atomics are not atomic across host threads), then the reach of each particle
        wp.launch(hydro.fill_values, dim=self.bin_count, inputs=[self.bin_h, s(0.0)], device=dev)
        wp.launch(hydro.bin_max_h, dim=n, inputs=[st.points, st.smoothing_length, s(1.0 / self.bin_cell), self.bin_count], outputs=[self.bin_h], device=dev)
        with self.launcher.rows():
            self.launcher.row_launch(
                hydro.neighbour_reach,
                inputs=[st.points, st.smoothing_length, self.reducer.slots, self.h_max_slot, s(self.bin_cell), self.bin_count, s(self.support), self.bin_h],
                outputs=[self.reach],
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
        if self.use_reach:
            nb.reach = self.reach
        if self.levels:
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
        st, s, fill = self.state, self.state.scalar, pairs.fill
        p = fill(
            pairs.particles(s), points=st.points, Y=Y, mass=st.mass, h=st.smoothing_length, density=st.density,
            pressure=st.pressure, p_over_rho2=st.p_over_rho2, sound_speed=st.sound_speed, omega=st.omega, active=st.active,
        )
        solve = {}
        if self.adaptive_h:
            solve = dict(eta=self.eta, h_min=s(0.0), h_max_allowed=s(1.0e30), tolerance=self.h_tolerance,
                         max_iterations=self.h_iterations, iterations=self.iterations)
        dens = fill(pairs.density_context(s), p=p, reach_parts=self.reach_parts, zeta=self.zeta, **solve)
        force = fill(
            pairs.force_context(s), p=p, alpha=self.alpha, beta=self.beta, visc_eps=self.visc_eps,
            visc_c_factor=self.visc_c_factor, alpha_u=self.alpha_u, viscous_phi_max=st.viscous_phi_max,
            alpha_particle=self.alpha_particle, div_v=self.div_v, v_signal=self.v_signal, halo=self.halo,
            balsara=self.balsara_factor if self.balsara else None,
        )
        grad = None
        if self.gradients:
            grad = fill(pairs.gradient_context(s), p=p, div_old=self.div_v_old, balsara=self.balsara_factor, limiter=self.limiter)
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
        if self.marks:
            wp.launch(hydro.fill_values, dim=self.reach_parts_flat.shape[0], inputs=[self.reach_parts_flat, st.scalar(0.0)], device=dev)
        split("density", lambda part, parts, dim: wp.launch(kernels.density, dim=dim, inputs=[part, parts, n, nb, dens], device=dev))
        self._after_density(Y)
        if self.gradients:
            split("gradients", lambda part, parts, dim: wp.launch(kernels.gradients, dim=dim, inputs=[part, parts, n, nb, grad], device=dev))
        if force.F is not F:
            force.F = F
        split("forces", lambda part, parts, dim: wp.launch(kernels.forces, dim=dim, inputs=[part, parts, n, nb, force], device=dev))
        for term in self.terms:
            if gravity or term is not self.gravity:
                term.accumulate(F)

    def _after_density(self, Y: wp.array) -> None:
        """What the force loop needs once h and density are known: h_max, the equation of state,
        the reach and the h-level grids."""
        st, dev, n = self.state, self.device, self.state.count
        # on one thread: split, these two short launches would save less than the hand-off costs
        if self.adaptive_h:
            self.reducer.max(st.smoothing_length, "h_max")
        wp.launch(hydro.ideal_gas_eos, dim=n, inputs=[Y, st.density, self.gamma], outputs=[st.pressure, st.sound_speed, st.p_over_rho2], device=dev)
        if self.use_reach:
            self._reach_launches()
        self.grid.sort_h(st.smoothing_length)
        if self.levels:
            lv = self.grid.levels
            wp.launch(hydro.h_levels, dim=n, inputs=[st.smoothing_length, lv.caps, self.levels], outputs=[lv.groups], device=dev)
            lv.build(st.points)

    def pairs_at(self, Y: wp.array) -> None:
        """The neighbour grids and equation of state of state Y at the current h and density, with
        no density or force pass: what a pair pass over a synchronised state needs (the pair kicks
        at a block's start, timesteps.py), the same whether the state was just evaluated or read
        from a checkpoint."""
        self._grid_at(Y)
        self._after_density(Y)

    def _grid_at(self, Y: wp.array) -> None:
        """The positions of state Y into the points array and the hash grid built from them."""
        self.launcher.row_launch(hydro.positions_from_state, inputs=[Y, self.state.points])
        self.grid.build(self.state.points)

    def add_gravity(self, G: wp.array) -> None:
        """G[:, 3:6] += the gravitational acceleration of the active particles at the positions
        and h of the last rhs() (which must have run with the same active set)."""
        self.gravity.accumulate(G)

    # ------------------------------------------------------------------ once per step

    def end_of_step(self, Y: wp.array, dt: wp.array) -> None:
        """After a step's last evaluation (at state Y, step dt[0] on the device): every term's
        once-per-step update (the switch's alpha_i, the periodic wrap). Device launches only."""
        for term in self.terms:
            term.end_of_step(Y, dt)

    def extra_state(self) -> dict:
        """Per-particle arrays beyond Y, F and h that a resumed run needs (checkpoints): the
        terms' state, and the previous div v of the gradient pass."""
        out = {}
        for term in self.terms:
            out.update(term.checkpoint_state())
        if self.gradients:
            out["VelocityDivergence"] = self.div_v_old
        return out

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
                inputs=[st.smoothing_length, st.sound_speed, st.viscous_phi_max, F, self.alpha, self.beta, self.c_courant, self.c_force],
                outputs=[st.dt_limit],
            )
            launcher.row_reduce(self.reducer, st.dt_limit, reduce_kernels.OP_MIN, "dt")

    def flag_bad_state(self, Y: wp.array) -> None:
        """Device flag: 1 if any particle holds a non-finite or negative-energy state."""
        st, launcher = self.state, self.launcher
        with launcher.rows():
            launcher.row_launch(reduce_kernels.state_flags, inputs=[Y, st.density, st.pressure], outputs=[st.scratch])
            launcher.row_reduce(self.reducer, st.scratch, reduce_kernels.OP_MAX, "bad")
