"""The right-hand side F = dY/dt of a scene, assembled from only the terms the scene declares.

``ForceModel.rhs`` is the one place where the order of a force evaluation is written:

    positions -> hash grid (+ its cell-ordered copy, neighbours.py)
              -> density (and h, if adaptive; with it the neighbour-reach marks and, for
                 self-gravity, the adaptive-softening zeta) -> equation of state
              -> [reach and h-level grids, if adaptive h in 2-D/3-D]
              -> [velocity gradients, if a viscosity switch or the Balsara factor is on]
              -> pressure + viscosity (+ conductivity) forces, de/dt -> [self-gravity, if the scene has it]

The pair loops (density, gradients, forces, gravity) are split over host threads on a CPU
(parallel.py); everything else is one launch.

Once per step, after the step's last evaluation, ``end_of_step`` advances the per-particle
viscosity coefficients of a switch and wraps positions into a periodic box (both device launches
inside the captured step).

Gravity code is neither compiled nor launched for a scene without a ``gravity`` section: the
gravity kernel modules are imported only when that section is present (the density pass's zeta
sum is behind a flag that is off without it).
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from .kernels import hydro
from .kernels import reduce as reduce_kernels
from .kernels.smoothing import KERNEL_IDS, SUPPORT_FACTORS
from .neighbours import NeighbourGrid
from .parallel import Launcher, pair_candidates
from .reduction import Reducer
from .state import ParticleState


class ForceModel:
    """Hydrodynamics (+ optional self-gravity) for one scene on one device."""

    #: adaptive h: bound each particle's pair-loop query by its neighbour reach (1-D: bins of
    #: max h, kernels/hydro.neighbour_reach; 2-D/3-D: the density pass's marks, reach_combine,
    #: with the h-level grids) instead of the global h_max; the pairs summed are unchanged
    REACH = True
    #: 2-D/3-D adaptive h: the hash-grid cell is the support of this quantile of h (measured on
    #: the 2 x 50 000 collision, benchmarks/bench_gravity.py --step; see the README)
    CELL_QUANTILE = 0.5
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
        gas, hydro_cfg = scene["gas"], scene["hydro"]
        visc = hydro_cfg["viscosity"]
        self.gamma = s(gas["gamma"])
        self.alpha = s(visc["alpha"])
        self.beta = s(visc["beta"])
        self.visc_eps = s(visc["epsilon"])
        # The report's sound speed sqrt((gamma-1)e) is the adiabatic one divided by sqrt(gamma).
        self.visc_c_factor = s(1.0 / math.sqrt(gas["gamma"]) if visc["sound_speed"] == "report" else 1.0)
        self.kernel = KERNEL_IDS[hydro_cfg.get("kernel", "cubic_spline")]
        self.support = SUPPORT_FACTORS[self.kernel]  # support radius / h
        self.form = 1 if visc.get("form", "monaghan") == "signal_velocity" else 0
        switch = visc.get("switch", "none")
        self.switch = {"none": 0, "morris_monaghan": 1, "cullen_dehnen": 2}[switch]
        self.balsara = bool(visc.get("balsara", False))
        self.alpha_min = s(visc.get("alpha_min", 0.0))
        self.visc_decay = s(visc.get("decay", 0.1))
        cond = hydro_cfg.get("conductivity")
        self.alpha_u = s(0.0 if cond is None else cond["alpha_u"])
        self.cond_signal = 0 if cond is None or cond["signal"] == "pressure" else 1
        init = scene["initial"]
        self.x_lo, self.period = s(0.0), s(0.0)
        if init["kind"] == "riemann_tube" and init.get("boundary", "free") == "periodic":
            lo, hi = init["x_range"]
            self.x_lo, self.period = s(lo), s(2.0 * (hi - lo))
        # div v and v_signal come from the force loop (switches); the Balsara factor and the
        # Cullen & Dehnen limiter need a velocity-gradient pass before it, in 2-D and 3-D only
        # (both are identically 1 in 1-D)
        self.gradients = (self.balsara or self.switch == 2) and self.dim > 1
        dummy = wp.zeros(1, dtype=s, device=self.device)
        n = state.count
        # per-particle viscosity state (a switch) and velocity-gradient quantities; one-element
        # placeholders when the scene does not use them (the kernels do not index them then)
        self.alpha_particle = wp.full(n, s(visc["alpha"]), dtype=s, device=self.device) if self.switch else dummy
        self.div_v = state.zeros() if self.switch else dummy
        self.v_signal = state.zeros() if self.switch else dummy
        self.div_v_old = state.zeros() if self.switch or self.gradients else dummy
        self.balsara_factor = state.zeros() if self.gradients else wp.ones(max(1, n if self.balsara else 1), dtype=s, device=self.device)
        self.limiter = state.zeros() if self.gradients else wp.ones(max(1, n if self.switch else 1), dtype=s, device=self.device)
        smoothing = hydro_cfg["smoothing"]
        self.adaptive_h = smoothing["mode"] == "adaptive"
        self.use_reach = bool(self.REACH and self.adaptive_h and (self.dim == 1 or n >= self.LEVELS_ABOVE))
        self.reach = state.zeros() if self.use_reach else dummy
        self.bin_h, self.bin_count, self.bin_cell, self._bins_version = dummy, 1, 1.0, None
        if self.adaptive_h:
            self.eta = s(smoothing["eta"])
            self.h_tolerance = s(smoothing["tolerance"])
            self.h_iterations = int(smoothing["max_iterations"])
            self.fast_h = bool(smoothing.get("fast", False))
            self.iterations = wp.zeros(state.count, dtype=int, device=self.device)
        integ = scene["integrator"]
        self.c_courant = s(integ["courant"])
        self.c_force = s(integ["force_factor"])
        self.launcher = Launcher(self.device, state.count, candidates=pair_candidates(scene, state.count, state.dimension))
        # 2-D/3-D adaptive h: one row of reach marks per thread part (see _reach_launches)
        self.marks = self.use_reach and self.dim > 1
        rows = self.launcher.parts if self.marks else 1
        self.reach_parts = wp.zeros((rows, n if self.marks else 1), dtype=s, device=self.device)
        self.reach_parts_flat = self.reach_parts.flatten()
        self.reducer = Reducer(state.count, s, self.device)
        self.h_max_slot = Reducer.SLOTS.index("h_max")
        # 2-D/3-D adaptive h: grouped grids per h level, for the neighbours of larger h
        self.levels = self.LEVELS if self.use_reach and self.dim > 1 else 0
        self.grid = NeighbourGrid(
            state.count, self.dim, self.device, s, levels=self.levels, support=self.support, points=state.points, h=state.smoothing_length
        )
        self._no_levels = (wp.zeros(1, dtype=wp.uint64, device=self.device), dummy)
        self._no_level_ids = wp.zeros(1, dtype=wp.int32, device=self.device)
        self.gravity = None
        if scene["gravity"] is not None:
            from .gravity import SelfGravity  # imported (and compiled) only for scenes with gravity

            G = (internal or {}).get("G", scene["gravity"]["G"])
            self.gravity = SelfGravity(
                G, state, self.grid, adaptive_h=self.adaptive_h, config=scene["gravity"], launcher=self.launcher, zeta_from_density=self.adaptive_h
            )
        # adaptive softening: zeta_i comes from the density pass (its pairs are the density's)
        self.want_zeta = self.gravity is not None and self.adaptive_h
        self.zeta = self.gravity.zeta if self.want_zeta else dummy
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
        # the median in a periodic 1-D tube, the CELL_QUANTILE of h in 2-D and 3-D.
        if self.period > 0.0:
            h_cell = float(np.median(h))
        elif self.use_reach and self.dim > 1:
            h_cell = float(np.quantile(h, self.CELL_QUANTILE))
        else:
            h_cell = h_max
        self.grid.fit(positions, self.support * h_cell, period=float(self.period))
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
        self.bin_cell = span / self.bin_count if self.period > 0.0 else width
        self.bin_h = wp.zeros(self.bin_count, dtype=s, device=self.device)

    def _reach_launches(self) -> None:
        """reach_i >= max h_j over the particles j that can interact with i (adaptive h): the
        force loop then queries support reach_i instead of support h_max."""
        st, dev, n, s = self.state, self.device, self.state.count, self.state.scalar
        if self.dim > 1:
            # the density passes marked every particle with the h of each support containing it
            wp.launch(hydro.reach_combine, dim=n, inputs=[st.smoothing_length, self.reach_parts, self.reach_parts.shape[0]], outputs=[self.reach], device=dev)
            return
        wp.launch(hydro.fill_values, dim=self.bin_count, inputs=[self.bin_h, s(0.0)], device=dev)
        wp.launch(hydro.bin_max_h, dim=n, inputs=[st.points, st.smoothing_length, s(1.0 / self.bin_cell), self.bin_count], outputs=[self.bin_h], device=dev)
        wp.launch(
            hydro.neighbour_reach,
            dim=n,
            inputs=[st.points, st.smoothing_length, self.reducer.slots, self.h_max_slot, s(self.bin_cell), self.bin_count, s(self.support), self.bin_h],
            outputs=[self.reach],
            device=dev,
        )

    # ------------------------------------------------------------------ the right-hand side

    def rhs(self, Y: wp.array, F: wp.array) -> None:
        """F = dY/dt at state Y (device arrays; Y and F shaped (N, 7)). No host copies."""
        st, dev, n = self.state, self.device, self.state.count
        wp.launch(hydro.positions_from_state, dim=n, inputs=[Y, st.points], device=dev)
        self.grid.build(st.points)
        split = self.launcher.split
        if self.marks:
            wp.launch(hydro.fill_values, dim=self.reach_parts_flat.shape[0], inputs=[self.reach_parts_flat, st.scalar(0.0)], device=dev)
        if self.adaptive_h:
            split("density", lambda part, parts, dim: wp.launch(
                hydro.density_adaptive_h,
                dim=dim,
                inputs=[
                    part, parts, n, self.grid.sorted_id, st.points, self.grid.sorted_points, self.grid.order, st.mass, self.eta,
                    st.scalar(0.0), st.scalar(1.0e30), self.h_tolerance, self.h_iterations, self.dim,
                    self.kernel, self.period, int(self.fast_h), int(self.marks), self.reach_parts, int(self.want_zeta),
                ],
                outputs=[st.smoothing_length, st.density, st.omega, self.iterations, self.zeta],
                device=dev,
            ))
            self.reducer.max(st.smoothing_length, "h_max")
        else:
            split("density", lambda part, parts, dim: wp.launch(
                hydro.density_fixed_h,
                dim=dim,
                inputs=[part, parts, n, self.grid.sorted_id, st.points, self.grid.sorted_points, self.grid.order, st.mass, st.smoothing_length, self.dim, self.kernel, self.period],
                outputs=[st.density, st.omega],
                device=dev,
            ))
        wp.launch(hydro.ideal_gas_eos, dim=n, inputs=[Y, st.density, self.gamma], outputs=[st.pressure, st.sound_speed, st.p_over_rho2], device=dev)
        if self.use_reach:
            self._reach_launches()
        self.grid.sort_h(st.smoothing_length)
        if self.levels:
            lv = self.grid.levels
            wp.launch(hydro.h_levels, dim=n, inputs=[st.smoothing_length, lv.caps, self.levels], outputs=[lv.groups], device=dev)
            lv.build(st.points)
            level_args = [lv.ids, lv.caps, self.levels, lv.groups]
        else:
            level_args = [*self._no_levels, 0, self._no_level_ids]
        if self.gradients:
            split("gradients", lambda part, parts, dim: wp.launch(
                hydro.velocity_gradients,
                dim=dim,
                inputs=[
                    part, parts, n, self.grid.id, st.points, Y, st.mass, st.smoothing_length, st.density, st.omega,
                    st.sound_speed, self.div_v_old, self.kernel, self.period, self.dim,
                ],
                outputs=[self.balsara_factor, self.limiter],
                device=dev,
            ))
        split("forces", lambda part, parts, dim: wp.launch(
            hydro.hydro_forces,
            dim=dim,
            inputs=[
                part, parts, n, self.grid.sorted_id, st.points, self.grid.sorted_points, self.grid.sorted_h, self.grid.order,
                Y, st.mass, st.smoothing_length, st.density, st.p_over_rho2,
                st.sound_speed, st.omega, self.reducer.slots, self.h_max_slot,
                self.alpha, self.beta, self.visc_eps, self.visc_c_factor, int(self.adaptive_h), self.dim,
                self.kernel, self.period, self.form,
                self.alpha_particle, int(self.switch != 0), self.balsara_factor, int(self.balsara),
                st.pressure, self.alpha_u, self.cond_signal, self.reach, int(self.use_reach), *level_args, int(self.switch != 0),
            ],
            outputs=[F, st.signal, self.div_v, self.v_signal],
            device=dev,
        ))
        if self.gravity is not None:
            self.gravity.accumulate(F)

    # ------------------------------------------------------------------ once per step

    def end_of_step(self, Y: wp.array, dt: wp.array) -> None:
        """After a step's last evaluation (at state Y, step dt[0] on the device): advance the
        switch's alpha_i over the step, wrap positions into a periodic box. Device launches only."""
        st = self.state
        if self.switch:
            wp.launch(
                hydro.viscosity_switch_update,
                dim=st.count,
                inputs=[
                    self.switch, dt, self.div_v, self.limiter, self.v_signal, st.sound_speed,
                    st.smoothing_length, self.alpha_min, self.alpha, self.visc_decay, st.scalar(self.support),
                ],
                outputs=[self.alpha_particle, self.div_v_old],
                device=self.device,
            )
        if self.period > 0.0:
            wp.launch(hydro.wrap_positions, dim=st.count, inputs=[Y, self.x_lo, self.period], device=self.device)

    def extra_state(self) -> dict:
        """Per-particle arrays beyond Y, F and h that a resumed run needs (checkpoints)."""
        out = {}
        if self.switch:
            out["ViscosityAlpha"] = self.alpha_particle
        if self.switch or self.gradients:
            out["VelocityDivergence"] = self.div_v_old
        return out

    # ------------------------------------------------------------------ step limits and checks

    def stable_time_step(self, F: wp.array) -> None:
        """Device min over particles of the CFL and force limits (needs rhs() just before)."""
        st = self.state
        wp.launch(
            reduce_kernels.courant_time_step,
            dim=st.count,
            inputs=[st.smoothing_length, st.sound_speed, st.signal, F, self.alpha, self.beta, self.c_courant, self.c_force],
            outputs=[st.dt_limit],
            device=self.device,
        )
        self.reducer.min(st.dt_limit, "dt")

    def flag_bad_state(self, Y: wp.array) -> None:
        """Device flag: 1 if any particle holds a non-finite or negative-energy state."""
        st = self.state
        wp.launch(reduce_kernels.state_flags, dim=st.count, inputs=[Y, st.density, st.pressure], outputs=[st.scratch], device=self.device)
        self.reducer.max(st.scratch, "bad")
