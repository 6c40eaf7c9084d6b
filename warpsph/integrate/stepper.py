"""The one time loop: advance an integrator through a list of target times, calling hooks.

Runs (run.py) and planet relaxation (relax.py) both step with :class:`Stepper`; they differ only
in their hooks. One pass of the loop is:

    dt      = the fixed dt, else the integrator's suggestion; shortened to land on the next target
    step    integrator.step(dt)            (a NumericalError inside names step and time)
    checks  bad-state flag of the new state, max_steps
    on_step(t, dt_taken)                   damping / relaxation, progress display (every step)
    at a target time: on_output(t)         snapshot, diagnostics row
    refit(t, at_output) -> bool            refit policy: True refits the neighbour grid now
    if targets remain:
        on_checkpoint(t)                   the hook decides whether a checkpoint is due, writes it
        should_stop() -> reason | None     a reason ends the loop early; run() returns it

Hooks are plain callables (None: not used). The loop owns the clock: ``t`` and ``step`` (read
them in hooks through the stepper), the next target's index ``next_target``, and the wall time of
the stepping itself (``stepping_seconds``: the first step, which loads kernels and captures the
step graph, and the output hook are not counted).

Failures raise NumericalError with a message "<label> N, t = T: what" (T in the scene's time
unit when ``units`` is given).
"""

from __future__ import annotations

import math
import time as clock
from typing import Callable

import numpy as np
import warp as wp

from warpsph.errors import NumericalError


def refit_at_outputs(t: float, at_output: bool) -> bool:
    """Refit policy of a run: refit the neighbour grid after every output (host copies then)."""
    return at_output


class RefitEvery:
    """Refit policy: refit when ``interval`` (internal time) has passed since the last refit."""

    def __init__(self, interval: float, t: float = 0.0):
        self.interval, self.last = interval, t

    def __call__(self, t: float, at_output: bool) -> bool:
        if t - self.last >= self.interval:
            self.last = t
            return True
        return False


class Stepper:
    """Steps ``integrator`` (whose force model is ``integrator.model``) to each of ``targets``.

    ``fixed_dt`` (internal units) replaces the integrator's suggestion; ``max_steps`` bounds the
    step count (a NumericalError when reached); ``t``, ``step``, ``next_target`` start a resumed
    loop where it stopped. ``units`` (warpsph.config.units.Units) scales times and energies in messages;
    ``label`` names a step in them ("step", "relaxation step").
    """

    def __init__(
        self,
        integrator,
        targets: list[float],
        *,
        fixed_dt: float | None = None,
        max_steps: int | None = None,
        on_step: Callable[[float, float], None] | None = None,
        on_output: Callable[[float], None] | None = None,
        refit: Callable[[float, bool], bool] = refit_at_outputs,
        on_checkpoint: Callable[[float], None] | None = None,
        should_stop: Callable[[], str | None] | None = None,
        t: float = 0.0,
        step: int = 0,
        next_target: int = 0,
        units=None,
        label: str = "step",
    ):
        self.integrator = integrator
        self.model = integrator.model
        self.targets = list(targets)
        self.fixed_dt = fixed_dt
        self.max_steps = max_steps
        self.on_step, self.on_output, self.refit = on_step, on_output, refit
        self.on_checkpoint, self.should_stop = on_checkpoint, should_stop
        self.t, self.step, self.next_target = t, step, next_target
        self.units, self.label = units, label
        self.steps_taken = 0  # by this loop (a resumed run counts from its resume)
        self.first_step_seconds = 0.0
        self.output_seconds = 0.0
        self._wall0 = None

    @property
    def finished(self) -> bool:
        return self.next_target >= len(self.targets)

    def time_text(self, t: float) -> str:
        return f"{t * (self.units.time if self.units is not None else 1.0):.6g}"

    def stepping_seconds(self) -> float:
        """Wall time of the stepping so far (without the first step and the output hook)."""
        if self._wall0 is None:
            return 0.0
        return clock.perf_counter() - self._wall0 - self.output_seconds - self.first_step_seconds

    def _fail(self, what: str, step: int | None = None):
        raise NumericalError(
            f"{self.label} {self.step if step is None else step}, t = {self.time_text(self.t)}: {what}"
        )

    def run(self) -> str | None:
        """Step until every target is reached (returns None) or should_stop gives a reason
        (returned). Raises NumericalError."""
        integ, device = self.integrator, self.model.device
        self._wall0 = clock.perf_counter()
        while not self.finished:
            target = self.targets[self.next_target]
            dt = self.fixed_dt if self.fixed_dt is not None else integ.dt_next
            if not (dt > 0.0 and math.isfinite(dt)):
                self._fail(f"the time step is {dt!r} (dt limit non-finite)")
            remaining = target - self.t
            if dt >= remaining * (1.0 - 1e-9):
                dt = remaining
            try:
                dt_taken, scalars = integ.step(dt)
            except NumericalError as exc:  # raised inside a step (rk45: no step size is accepted)
                self._fail(f"{exc}{no_step_cause(self.model.state, self.units)}", step=self.step + 1)
            self.step += 1
            self.steps_taken += 1
            if self.steps_taken == 1:
                # the first step loads (or compiles) the kernels and captures the step graph
                wp.synchronize_device(device)
                self.first_step_seconds = clock.perf_counter() - self._wall0
            self.t = target if dt_taken == remaining else self.t + dt_taken
            if scalars["bad"] != 0.0:
                self._fail(describe_bad_state(self.model.state))
            if self.max_steps is not None and self.step >= self.max_steps:
                self._fail(f"reached integrator.max_steps ({self.max_steps})")
            if self.on_step is not None:
                self.on_step(self.t, dt_taken)
            at_output = self.t >= target
            if at_output:
                self.next_target += 1
                if self.on_output is not None:
                    wall = clock.perf_counter()
                    self.on_output(self.t)
                    self.output_seconds += clock.perf_counter() - wall
            if self.refit(self.t, at_output):
                self.model.refit_grid()
            if self.finished:
                break
            if self.on_checkpoint is not None:
                self.on_checkpoint(self.t)
            reason = self.should_stop() if self.should_stop is not None else None
            if reason:
                return reason
        wp.synchronize_device(device)
        return None


def no_step_cause(state, units=None) -> str:
    """Why no step is possible from a finite state: the particle whose internal energy reaches 0
    soonest at its current de/dt (rk45 then rejects every step: the stages' e < 0 gives a
    non-finite sound speed). Empty if no energy is falling."""
    e, dedt = state.Y.numpy()[:, 6].astype(np.float64), state.F.numpy()[:, 6].astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_zero = np.where((dedt < 0) & np.isfinite(e), e / -dedt, np.inf)
    i = int(np.argmin(t_zero))
    if not np.isfinite(t_zero[i]):
        return ""
    u_e = units.specific_energy if units is not None else 1.0
    u_t = units.time if units is not None else 1.0
    return (
        f"; internal_energy of particle_id {int(state.particle_id[i])} is {e[i] * u_e:.3e} "
        f"and reaches 0 within {t_zero[i] * u_t:.3e} (de/dt = {dedt[i] * u_e / u_t:.3e})"
    )


def describe_bad_state(state) -> str:
    """Name the first non-finite (or negative-energy) quantity and how many particles hold it."""
    Y = state.Y.numpy()
    rho = state.density.numpy()
    p = state.pressure.numpy()
    checks = [
        ("position", ~np.all(np.isfinite(Y[:, 0:3]), axis=1)),
        ("velocity", ~np.all(np.isfinite(Y[:, 3:6]), axis=1)),
        ("internal_energy", ~np.isfinite(Y[:, 6])),
        ("density", ~np.isfinite(rho)),
        ("pressure", ~np.isfinite(p)),
    ]
    for name, bad in checks:
        if bad.any():
            first = int(state.particle_id[np.argmax(bad)])
            return f"{name} is non-finite for {int(bad.sum())} particle(s) (first: particle_id {first})"
    neg = Y[:, 6] < 0
    if neg.any():
        first = int(state.particle_id[np.argmax(neg)])
        return (
            f"internal_energy is negative for {int(neg.sum())} particle(s) (first: particle_id {first}, "
            f"e = {Y[np.argmax(neg), 6]:.3e})"
        )
    return "a non-finite value appeared"
