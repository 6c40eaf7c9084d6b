"""Individual time steps: kick-drift-kick leapfrog on hierarchical power-of-two time bins.

``integrator.timesteps: individual`` (scene key). One call of :meth:`IndividualLeapfrog.step`
advances every particle through one *block* of length T (the time loop's step, stepper.py) and
ends with all of them synchronised, so outputs, checkpoints and t_end, which the loop reaches only
at step ends, always see a synchronised state: positions, velocities and energies at the same
time and derivatives evaluated there, the invariant of the global leapfrog (integrators.py).

Inside a block (kernels/timebins.py): particle i takes steps dt_i = T / 2^k_i, k_i in 0 .. B
(B = ``integrator.time_bins``), the largest that is not above its own limit (the CFL and force
limits of reduce.courant_time_step) and that starts on a tick where its bin is synchronised
(Springel 2005, sec. 4; SWIFT). A substep goes from one tick to the next tick at which some step
ends: every particle is drifted and predicted to it, and only the particles whose step ends
there (``state.active``) get a new density, h, force and gravity (the pair kernels and gravity
skip the others); their closing half kick follows, then their next bin: the largest step their
own limit allows, made finer where a neighbour's bin is more than 2 finer (Saitoh & Makino 2009),
and their opening half kick; an inactive neighbour more than 2 bins coarser than an active
particle's new bin is woken, its step cut short (Durier & Dalla Vecchia 2012; the limiter pass,
kernels/pairs/limiter.py).
Inactive particles enter their neighbours' sums with their drifted positions, predicted
velocities and energies, with adaptive h also predicted h and density (from the div v of their
last evaluation; the pressure from the predicted density and energy), and the Omega of their
last evaluation.

The block length T is the smallest limit times the largest power of two 2^m that keeps
T <= the largest limit and m <= B - 2: the particles with the smallest limit start in bin m and
two finer bins are left for limits that fall within the block. A particle whose limit falls
below T / 2^B stops the run (NumericalError naming the key to raise).

With every limit within a factor 2 of the smallest, T is the global leapfrog's dt and every
particle sits in bin 0: the step is then the global leapfrog's, operation for operation (the
tests compare the two bitwise).

Gravity (``integrator.gravity_steps``). ``block`` (the default) evaluates self-gravity for
every particle once per block, at its end (the last substep, where every particle is active),
and holds g_i of the block's start frozen through the block: F_i is the hydrodynamic derivative
plus that g_i, so the kicks on the particle's own bins kick gravity too, and gas whose pressure
balances gravity stays balanced at every kick. The block's last closing kick adds
(T/2 - dt_i/2)(g_new - g_old), so that each particle's gravity impulse over the block is
T/2 (g_old + g_new), the same trapezoid for all, whatever their bins: with the direct sum the
total momentum is conserved to round-off. T is also at most min_i C_grav sqrt(h_i / |g_i|)
(``integrator.gravity_factor``), the time over which g may stay frozen. With one bin the step
is the global leapfrog's bit for bit. ``split`` evaluates gravity the same way but gives it
as two half kicks at the block's ends, T/2 g_old at its start and T/2 g_new at its end, with
the hydrodynamics on each particle's bins in between (a multiple-time-step leapfrog: Tuckerman,
Berne & Martyna 1992): both kicks are given at the synchronised positions g was evaluated at,
so the pairs' gravitational torques cancel as in the global leapfrog, where held gravity, given
at the positions the hydrodynamics has moved a fine particle to, does not conserve angular
momentum. The fine particles' velocities then carry the early gravity kick through the block;
the hydrodynamics sees them as with held gravity (the prediction subtracts (T/2 - t) g_old,
kernels/timebins.predict). ``particle`` gives the active particles new gravity at every
substep like the other forces.

Pairwise kicks (``integrator.hydro_kicks: pairwise``; kernels/pairs/pair_kicks.py): after the
limiter, one more pass over the pairs works out what each pair owes its members beyond their
own kicks, so that every pair's hydrodynamic impulse is equal and opposite; it is paid at the
particle's next closing kick, and all of it by the block's end. The block's first pass is made
from the synchronised state (``ForceModel.pairs_at``), the same after a checkpoint.

The host reads the reducer's slots once per substep (the tick of the next step end, the count
of active particles, the bad-state and unfit flags); everything else stays on the device, and a
substep is one captured graph whose tick values are device arrays written before each replay.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from warpsph.config.scheme import GravitySteps
from warpsph.errors import NumericalError
from warpsph.integrate.integrators import Integrator
from warpsph.kernels import hydro
from warpsph.kernels.pairs.limiter import limiter_context, limiter_kernel
from warpsph.kernels.pairs.pair_kicks import pair_kick_context, pair_kicks_kernel
from warpsph.kernels.pairs.structs import fill
from warpsph.kernels.timebins import BinOptions, block_fields, timebin_kernels


class IndividualLeapfrog(Integrator):
    """Leapfrog (KDK) with individual, hierarchical power-of-two time steps (module docstring)."""

    name = "leapfrog-individual"
    #: the block may be 2^(B - SPARE_BINS) times the smallest limit: SPARE_BINS finer bins are
    #: left for particles whose limit falls within the block (a shock arriving)
    SPARE_BINS = 2

    def __init__(self, model, integrator):
        super().__init__(model, integrator)
        self.bins = int(integrator.time_bins)
        st, dev, n = self.state, self.device, self.state.count
        self.Y_pred = self._zeros()
        self.tick_begin = wp.zeros(n, dtype=wp.int32, device=dev)
        self.tick_end = wp.zeros(n, dtype=wp.int32, device=dev)
        self.time_bin = wp.zeros(n, dtype=wp.int32, device=dev)
        self.tick_end_value = st.zeros()  # tick_end as a scalar, for the reducer's min
        self.unfit = st.zeros()  # 1 where a limit is below the finest bin's step
        self.ticks = wp.zeros(2, dtype=wp.int32, device=dev)  # [t_now, t_next] of a substep
        self.tick_dt = wp.zeros(1, dtype=self.scalar, device=dev)
        self.bin_floor = wp.zeros(n, dtype=wp.int32, device=dev)  # limiter: the finest bin of i's neighbours - 2
        self.wake = wp.full(n, -1, dtype=wp.int32, device=dev)  # limiter: the bin an inactive particle is woken into
        self.limiter = limiter_kernel(model.scheme, self.scalar) if integrator.limiter else None
        fields = model.fields
        # adaptive h: h and density of each particle's last evaluation, and its div v
        self.h_eval, self.density_eval, self.div_v = st.zeros(), st.zeros(), fields.div_v
        self._limiter_ctx = None
        # the step each particle finished at the substep (0 if none): a viscosity switch's alpha_i
        # is advanced over it (terms/viscosity_switch.py), once per evaluation of i
        self.step_done = fields.step_done
        # the pairwise kicks' marks of the inactive neighbours of active particles
        self.halo = fields.halo
        self.has_gravity = model.gravity is not None
        # self-gravity once per block (module docstring, "Gravity"): g of the block's start, held
        # through the block (F = hydro + G), and g of its end (columns 3-5)
        gravity_steps = GravitySteps.named(integrator.gravity_steps)
        self.block_gravity = self.has_gravity and gravity_steps in (GravitySteps.BLOCK, GravitySteps.SPLIT)
        # split: the block's gravity as two half kicks at its ends (module docstring)
        self.split_gravity = self.block_gravity and gravity_steps is GravitySteps.SPLIT
        self.G = (
            self._zeros() if self.block_gravity else st.F
        )  # g of the block's start; never read without block gravity
        self.G_new = self._zeros() if self.block_gravity else st.F  # g of the block's end
        self.dt_gravity = st.zeros() if self.block_gravity else None
        self.c_gravity = self.scalar(integrator.gravity_factor)
        # pairwise hydrodynamic kicks (kernels/pairs/pair_kicks.py): each particle's kick weights
        # at the current tick, and what the pairs owe it at its next closing kick
        self.pair_kicks = pair_kicks_kernel(model.scheme, self.scalar) if model.scheme.pair_kicks else None
        self.kick_close, self.kick_open, self.pending = st.zeros(), st.zeros(), self._zeros()
        options = BinOptions(
            block_gravity=self.block_gravity,
            split_gravity=self.split_gravity,
            pair_kicks=self.pair_kicks is not None,
            predict_h=model.scheme.adaptive_h,
            dimension=st.dimension,
        )
        self.kernels = timebin_kernels(options, self.scalar)
        self.fields = self._block_fields()
        self._kick_ctx = None
        self.substeps = 0
        # what the first block of a resumed run reads beyond Y, F and h: every particle's limit
        # (its bin) and what inactive neighbours contribute from their last evaluation; the
        # fields of the scheme (div v, zeta, the gradient pass's factors) are declared with theirs
        fields.keep("TimeStepLimit", st.dt_limit)
        fields.keep("Density", st.density)
        fields.keep("Omega", st.omega)
        if self.block_gravity:
            fields.keep("GravityAcceleration", self.G)
        #: single-particle force evaluations (sum of the active counts; N per global step)
        self.particle_evaluations = 0.0
        #: single-particle gravity evaluations (N per block with block gravity)
        self.gravity_evaluations = 0.0

    def _block_fields(self):
        """The time-bin kernels' struct (kernels/timebins.block_fields); its arrays keep their
        addresses for the life of the integrator, so one struct serves every launch and graph."""
        st = self.state
        f = block_fields(self.scalar)()
        f.Y, f.F, f.Y_pred, f.dt_limit, f.dt, f.bins = st.Y, st.F, self.Y_pred, st.dt_limit, self.dt_device, self.bins
        f.ticks, f.tick_dt, f.tick_begin, f.tick_end = self.ticks, self.tick_dt, self.tick_begin, self.tick_end
        f.tick_end_value, f.time_bin, f.unfit, f.active = self.tick_end_value, self.time_bin, self.unfit, st.active
        f.bin_floor, f.wake, f.halo = self.bin_floor, self.wake, self.halo
        f.h, f.density, f.h_eval, f.density_eval = st.smoothing_length, st.density, self.h_eval, self.density_eval
        f.div_v, f.step_done, f.kick_close, f.kick_open = self.div_v, self.step_done, self.kick_close, self.kick_open
        f.pending, f.G, f.G_new = self.pending, self.G, self.G_new
        return f

    # ------------------------------------------------------------------ block length

    def block_length(self, dt_min: float, dt_max: float) -> float:
        """dt_min 2^m, m the largest with dt_min 2^m <= dt_max and m <= bins - SPARE_BINS."""
        m = 0
        while m < self.bins - self.SPARE_BINS and dt_min * 2.0 ** (m + 1) <= dt_max:
            m += 1
        return dt_min * 2.0**m

    def block_length_from(self, scalars: dict) -> float:
        """The next block's length from the reducer's slots: block_length of the smallest and
        largest limits, with block gravity also at most the gravity limit (kernels/timebins.
        gravity_time_step): the largest dt_min 2^m under it, or the limit itself below dt_min."""
        if not self.block_gravity:
            return self.block_length(scalars["dt"], scalars["dt_max"])
        cap = min(scalars["dt_max"], scalars["dt_gravity"])
        if cap < scalars["dt"]:
            return cap
        return self.block_length(scalars["dt"], cap)

    def _gravity_launches(self, G) -> None:
        """g_i of every particle (all active, just evaluated) into G, F += G, and the gravity
        limit of the next block into the reducer's dt_gravity slot."""
        st, dev, k = self.state, self.device, self.kernels
        wp.launch(k.clear_gravity, dim=st.count, inputs=[G], device=dev)
        self.model.add_gravity(G)
        wp.launch(k.add_gravity, dim=st.count, inputs=[st.F, G, st.active], device=dev)
        wp.launch(
            k.gravity_time_step,
            dim=st.count,
            inputs=[st.smoothing_length, G, self.c_gravity],
            outputs=[self.dt_gravity],
            device=dev,
        )
        self.model.reducer.min(self.dt_gravity, "dt_gravity")

    def _finish_launches(self):
        super()._finish_launches()
        self.model.reducer.max(self.state.dt_limit, "dt_max")

    def _read(self) -> dict:
        scalars = self.model.reducer.read()
        self.dt_next = self.block_length_from(scalars)
        return scalars

    def start(self) -> dict:
        self.state.active.fill_(1.0)
        if self.block_gravity:
            self.model.rhs(self.state.Y, self.state.F, gravity=False)
            self._gravity_launches(self.G)
            self.evaluations += 1
            self._finish_launches()
            scalars = self._read()
        else:
            scalars = super().start()
        self.particle_evaluations += self.state.count
        if self.has_gravity:
            self.gravity_evaluations += self.state.count
        return scalars

    # ------------------------------------------------------------------ one block

    def _open_launches(self):
        st, dev, r = self.state, self.device, self.model.reducer
        if self.pair_kicks is not None:  # the synchronised state, before any opening kick
            self._copy(st.Y, self.Y_pred)
        wp.launch(self.kernels.open_block, dim=st.count, inputs=[self.fields], device=dev)
        r.min(self.tick_end_value, "next_tick")
        r.sum(self.unfit, "unfit")
        if self.pair_kicks is not None:
            # the opening kicks' pair weights: the pairs at the synchronised state Y, every
            # particle active (the same launches after a checkpoint as within a run)
            wp.launch(hydro.fill_values, dim=st.count, inputs=[st.active, self.scalar(1.0)], device=dev)
            wp.launch(hydro.fill_values, dim=st.count, inputs=[self.halo, self.scalar(0.0)], device=dev)
            self.model.pairs_at(self.Y_pred)
            self._pair_kick_launches(own=False)

    def _substep_launches(self, last: bool = False):
        """One substep (module docstring); ``last``: it ends the block (every particle active),
        where block gravity is evaluated for all."""
        st, dev, model, r = self.state, self.device, self.model, self.model.reducer
        k, fields = self.kernels, self.fields
        wp.launch(k.drift_all, dim=st.count, inputs=[st.Y, self.ticks, self.tick_dt], device=dev)
        wp.launch(k.predict, dim=st.count, inputs=[fields], device=dev)
        model.rhs(self.Y_pred, st.F, gravity=not self.block_gravity)
        if self.block_gravity:
            if last:  # every particle active: the block's end gravity, F = hydro + g_new
                self._gravity_launches(self.G_new)
            else:  # the active particles' new hydrodynamic derivative + the block's gravity
                wp.launch(k.add_gravity, dim=st.count, inputs=[st.F, self.G, st.active], device=dev)
        model.stable_time_step(st.F)
        wp.launch(k.close, dim=st.count, inputs=[fields], device=dev)
        if self.block_gravity and last:
            wp.launch(k.copy_gravity, dim=st.count, inputs=[self.G_new, self.G], device=dev)
        if self.limiter is not None:  # without it bin_floor stays 0 and no particle is woken
            nb, ctx, n = model.neighbour_struct(), self._limiter_context(), st.count
            model.launcher.split(
                "time_step_limiter",
                lambda part, parts, dim: wp.launch(self.limiter, dim=dim, inputs=[part, parts, n, nb, ctx], device=dev),
            )
        wp.launch(k.reopen, dim=st.count, inputs=[fields], device=dev)
        if self.pair_kicks is not None:  # the bins are final: each pair's share beyond its members' own kicks
            self._pair_kick_launches()
        model.end_of_step(st.Y, self.dt_device)
        r.max(st.dt_limit, "dt_max")
        r.min(self.tick_end_value, "next_tick")
        r.sum(st.active, "active")
        r.sum(self.unfit, "unfit")
        model.flag_bad_state(st.Y)

    def _pair_kick_launches(self, own: bool = True):
        """The pair-kick pass (kernels/pairs/pair_kicks.py): after the limiter within a block
        (``own``: the active particles had their own kicks), or at a block's start."""
        st, model, dev, n = self.state, self.model, self.device, self.state.count
        if self._kick_ctx is None:
            self._kick_ctx = {}
            force = model.pair_contexts(self.Y_pred)[1]
            for flag in (0, 1):
                self._kick_ctx[flag] = fill(
                    pair_kick_context(self.scalar),
                    p=force.p,
                    f=force,
                    kick_close=self.kick_close,
                    kick_open=self.kick_open,
                    Y=st.Y,
                    pending=self.pending,
                    F=st.F,
                    G=self.G,
                    block_gravity=int(self.block_gravity),
                    own=flag,
                    ticks=self.ticks,
                    tick_dt=self.tick_dt,
                )
        nb, ctx, kernel = model.neighbour_struct(), self._kick_ctx[int(own)], self.pair_kicks
        model.launcher.split(
            "pair_kicks",
            lambda part, parts, dim: wp.launch(kernel, dim=dim, inputs=[part, parts, n, nb, ctx], device=dev),
        )

    def _limiter_context(self):
        """The limiter's struct: the particle fields of the evaluation at Y_pred, bins, outputs."""
        if self._limiter_ctx is None:
            self._limiter_ctx = fill(
                limiter_context(self.scalar),
                p=self.model.pair_contexts(self.Y_pred)[0].p,
                time_bin=self.time_bin,
                bin_floor=self.bin_floor,
                wake=self.wake,
                pair_list=self.model.fields.get("pair_list"),
                pair_count=self.model.fields.get("pair_count"),
            )
        return self._limiter_ctx

    def _check_fit(self, scalars: dict, T: float) -> None:
        if scalars["unfit"] > 0.0:
            raise NumericalError(
                f"{int(scalars['unfit'])} particle(s) need a step below the finest time bin "
                f"(block {T:.4g} / 2^{self.bins} internal time units); raise integrator.time_bins"
            )

    def step(self, dt: float) -> tuple[float, dict]:
        """Advance every particle through one block of length dt (module docstring)."""
        end = 1 << self.bins
        self._set_dt(dt)
        self.tick_dt.fill_(self.scalar(dt / end))
        self.graphs.run("open_block", self._open_launches)
        scalars = self.model.reducer.read()
        self._check_fit(scalars, dt)
        tick = 0
        host_ticks = np.zeros(2, dtype=np.int32)
        while tick < end:
            next_tick = int(scalars["next_tick"])
            host_ticks[:] = (tick, next_tick)
            self.ticks.assign(host_ticks)
            if self.block_gravity and next_tick == end:
                self.graphs.run("last_substep", lambda: self._substep_launches(last=True))
            else:
                self.graphs.run("substep", self._substep_launches)
            scalars = self.model.reducer.read()
            self._check_fit(scalars, dt)
            self.substeps += 1
            self.evaluations += 1
            self.particle_evaluations += scalars["active"]
            if self.has_gravity and (not self.block_gravity or next_tick == end):
                self.gravity_evaluations += self.state.count if self.block_gravity else scalars["active"]
            if scalars["bad"] > 0.0:
                break  # the time loop names the bad quantity
            tick = next_tick
        self.dt_next = self.block_length_from(scalars)
        return dt, scalars
