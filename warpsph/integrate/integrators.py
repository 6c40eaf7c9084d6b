"""Time integrators on device arrays: leapfrog (KDK), classic RK4, adaptive RK45 (Dormand-Prince).

Each integrator keeps one invariant: after ``start`` and after every ``step``, ``state.F`` holds
dY/dt at ``state.Y`` (and the density, pressure, ... of that state). A step is a fixed list of
kernel launches; the only device->host copy is the small array of step scalars (time-step limit,
error norm, bad-state flag) read once per attempt, which the host needs to choose the next step.
"""

from __future__ import annotations

import math
import os

import numpy as np
import warp as wp

from warpsph.errors import NumericalError
from warpsph.kernels import integrate as ik
from warpsph.kernels import reduce as rk
from warpsph.model.state import COLUMNS


class Integrator:
    name = "base"
    #: evaluations of the right-hand side per step attempt (for the cost per particle-step)
    evaluations_per_step = 1
    #: a fixed dt above this multiple of the Courant limit (at the scene's courant factor) is
    #: refused unless forced. Measured on the lab tube (h = 0.01, C = 0.3, limit 0.00115):
    #: leapfrog survives 3.5x and fails at 3.9x; RK4 survives 8.7x.
    stability_multiple = 3.5

    def __init__(self, model, integrator):
        """``integrator``: the run's params.IntegratorParams (``params.integrator``)."""
        self.model = model
        self.state = model.state
        self.device = model.device
        self.scalar = self.state.scalar
        self.shape = (self.state.count, COLUMNS)
        self.dt_next = None  # suggested next step (adaptive)
        self.evaluations = 0
        self.dt_device = wp.zeros(1, dtype=self.scalar, device=self.device)
        self.graphs = StepGraphs(model.launcher, lambda: self.model.grid.version)

    def _zeros(self):
        return wp.zeros(self.shape, dtype=self.scalar, device=self.device)

    def _set_dt(self, dt: float) -> None:
        self.dt_device.fill_(self.scalar(dt))

    def _combine(self, Y0, dt_scale, stages, coefficients, out, dt=None):
        """out = Y0 + dt_scale dt sum_s c_s K_s (up to 7 stages); dt is the device step size."""
        K = list(stages) + [stages[0]] * (7 - len(stages))
        c = [self.scalar(v) for v in coefficients] + [self.scalar(0.0)] * (7 - len(coefficients))
        dt = self.dt_device if dt is None else dt
        wp.launch(
            ik.linear_combination,
            dim=self.state.count,
            inputs=[Y0, dt, self.scalar(dt_scale), *K, *c],
            outputs=[out],
            device=self.device,
        )

    def _copy(self, src, dst):
        wp.launch(ik.copy_rows, dim=self.state.count, inputs=[src], outputs=[dst], device=self.device)

    def _finish_launches(self):
        """Once-per-step updates (viscosity switch, periodic wrap), then step limits and the
        bad-state flag of the new state (device side): one row segment (parallel.Launcher.rows)."""
        with self.model.launcher.rows():
            self.model.end_of_step(self.state.Y, self.dt_device)
            self.model.stable_time_step(self.state.F)
            self.model.flag_bad_state(self.state.Y)

    def _read(self) -> dict:
        scalars = self.model.reducer.read()
        self.dt_next = scalars["dt"]
        return scalars

    def start(self) -> dict:
        self.model.rhs(self.state.Y, self.state.F)
        self.evaluations += 1
        self._finish_launches()
        return self._read()

    def _step_launches(self):
        raise NotImplementedError

    def step(self, dt: float) -> tuple[float, dict]:
        """Advance by dt: one replay of the captured step, then the one host read."""
        self._set_dt(dt)
        self.graphs.run("step", self._step_launches)
        self.evaluations += self.evaluations_per_step
        return dt, self._read()


class StepGraphs:
    """Replays a fixed sequence of launches as captured graphs (CPU or CUDA).

    The first call of a sequence runs it directly (so Warp loads its modules), the second
    captures it and every later call replays it, which removes the per-launch Python overhead.
    On a CPU with several threads the capture is a parallel.Program: serial graphs with the
    split pair loops' parts between them, replayed side by side. A sequence is recaptured when
    the neighbour grid is reallocated (its id is baked in). Set WARPSPH_NO_GRAPHS=1 to launch
    directly every time.
    """

    def __init__(self, launcher, version):
        self.launcher = launcher
        self.version = version
        self.enabled = not os.environ.get("WARPSPH_NO_GRAPHS")
        self.graphs = {}
        self.warm = set()

    def run(self, name, launches):
        key = (name, self.version())
        program = self.graphs.get(key)
        if program is not None:
            program.replay()
            return
        if not self.enabled or key not in self.warm:
            self.warm.add(key)
            launches()
            return
        program = self.launcher.capture(launches)
        self.graphs = {k: g for k, g in self.graphs.items() if k[1] == key[1]}
        self.graphs[key] = program
        program.replay()


class Leapfrog(Integrator):
    """Kick-drift-kick with a predicted velocity/energy for the force evaluation:

        v_1/2 = v_n + dt/2 a_n,  e_1/2 = e_n + dt/2 (de/dt)_n
        x_n+1 = x_n + dt v_1/2
        a_n+1 = a(x_n+1, v_1/2 + dt/2 a_n, e_1/2 + dt/2 (de/dt)_n)
        v_n+1 = v_1/2 + dt/2 a_n+1, e_n+1 = e_1/2 + dt/2 (de/dt)_n+1
    Second order; one force evaluation per step.
    """

    name = "leapfrog"

    def __init__(self, model, integrator):
        super().__init__(model, integrator)
        self.Y_pred = self._zeros()

    def _step_launches(self):
        st, half, launcher = self.state, self.scalar(0.5), self.model.launcher
        with launcher.rows():
            launcher.row_launch(ik.kick, inputs=[st.Y, st.F, self.dt_device, half], outputs=[st.Y])
            launcher.row_launch(ik.drift, inputs=[st.Y, self.dt_device])
            launcher.row_launch(ik.kick, inputs=[st.Y, st.F, self.dt_device, half], outputs=[self.Y_pred])
        self.model.rhs(self.Y_pred, st.F)
        with launcher.rows():
            launcher.row_launch(ik.kick, inputs=[st.Y, st.F, self.dt_device, half], outputs=[st.Y])
            self._finish_launches()


class RK4(Integrator):
    """Classic fourth-order Runge-Kutta; k1 is the derivative left by the previous step."""

    name = "rk4"
    evaluations_per_step = 4
    stability_multiple = 8.0

    def __init__(self, model, integrator):
        super().__init__(model, integrator)
        self.Y_stage, self.k2, self.k3, self.k4 = self._zeros(), self._zeros(), self._zeros(), self._zeros()

    def _step_launches(self):
        st, rhs = self.state, self.model.rhs
        k1 = st.F
        self._combine(st.Y, 0.5, [k1], [1.0], self.Y_stage)
        rhs(self.Y_stage, self.k2)
        self._combine(st.Y, 0.5, [self.k2], [1.0], self.Y_stage)
        rhs(self.Y_stage, self.k3)
        self._combine(st.Y, 1.0, [self.k3], [1.0], self.Y_stage)
        rhs(self.Y_stage, self.k4)
        self._combine(st.Y, 1.0, [k1, self.k2, self.k3, self.k4], [1 / 6, 1 / 3, 1 / 3, 1 / 6], st.Y)
        rhs(st.Y, st.F)
        self._finish_launches()


# Dormand & Prince (1980) RK5(4)7M, the tableau of scipy's RK45.
DP_C = [0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0]
DP_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
DP_B = DP_A[6]
DP_E = [-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40]  # b - bhat


class RK45(Integrator):
    """Adaptive Dormand-Prince RK5(4) with scipy's error control (solve_ivp's RK45).

    err = dt sum_s E_s k_s; accepted when the RMS of err / (atol + rtol max(|y_n|, |y_n+1|)) over
    the active components is < 1; the step factor is 0.9 norm^(-1/5) clipped to [0.2, 10]
    (no growth right after a rejection). First-same-as-last: k7 of a step is k1 of the next.
    """

    name = "rk45"
    evaluations_per_step = 6
    SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0

    def __init__(self, model, integrator):
        super().__init__(model, integrator)
        self.rtol, self.atol = integrator.rtol, integrator.atol
        self.K = [self.state.F] + [self._zeros() for _ in range(6)]
        self.Y_stage, self.Y_new, self.E, self.zero = self._zeros(), self._zeros(), self._zeros(), self._zeros()
        self.one = wp.ones(1, dtype=self.scalar, device=self.device)
        self.active_components = self.state.count * (2 * self.state.dimension + 1)
        self.rejected_steps = 0
        self.t_scale = 1.0

    def _error_sum(self, E, Y0, Y1, dt):
        """Device: sum of squared scaled errors into the reducer's 'error' slot."""
        st, s = self.state, self.scalar
        wp.launch(
            rk.error_ratio_sq,
            dim=st.count,
            inputs=[E, Y0, Y1, dt, s(1.0), s(self.rtol), s(self.atol), st.dimension],
            outputs=[st.scratch],
            device=self.device,
        )
        self.model.reducer.sum(st.scratch, "error")

    def _rms(self) -> float:
        return math.sqrt(self.model.reducer.read()["error"] / self.active_components)

    def start(self):
        scalars = super().start()
        self.dt_next = self._initial_step()
        return scalars

    def _initial_step(self) -> float:
        """scipy's select_initial_step (Hairer, Norsett & Wanner, sec. II.4)."""
        st = self.state
        Y0, F0 = st.Y, self.K[0]
        self._error_sum(Y0, Y0, Y0, self.one)
        d0 = self._rms()
        self._error_sum(F0, Y0, Y0, self.one)
        d1 = self._rms()
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        self._set_dt(h0)
        self._combine(Y0, 1.0, [F0], [1.0], self.Y_stage)
        F1 = self.K[1]
        self.model.rhs(self.Y_stage, F1)
        self._combine(F1, -1.0, [F0], [1.0], self.E, dt=self.one)  # E = F1 - F0
        self._error_sum(self.E, Y0, Y0, self.one)
        d2 = self._rms() / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1 / 5)
        # restore the derivative and the density etc. of the current state
        self.model.rhs(Y0, F0)
        self.evaluations += 2
        return min(100 * h0, h1)

    def _attempt_launches(self):
        st, K, rhs = self.state, self.K, self.model.rhs
        for s in range(1, 6):
            self._combine(st.Y, 1.0, K[:s], DP_A[s], self.Y_stage)
            rhs(self.Y_stage, K[s])
        self._combine(st.Y, 1.0, K[:6], DP_B, self.Y_new)
        rhs(self.Y_new, K[6])
        self._combine(self.zero, 1.0, K, DP_E, self.E, dt=self.one)  # E = sum_s E_s k_s
        self._error_sum(self.E, st.Y, self.Y_new, self.dt_device)

    def _accept_launches(self):
        st = self.state
        self._copy(self.Y_new, st.Y)
        self._copy(self.K[6], self.K[0])  # first same as last
        self._finish_launches()

    def step(self, dt):
        rejected = False
        while True:
            self._set_dt(dt)
            self.graphs.run("attempt", self._attempt_launches)
            self.evaluations += self.evaluations_per_step
            norm = self._rms()
            if norm < 1.0:
                factor = self.MAX_FACTOR if norm == 0 else min(self.MAX_FACTOR, self.SAFETY * norm**-0.2)
                if rejected:
                    factor = min(1.0, factor)
                break
            rejected = True
            self.rejected_steps += 1
            factor = self.MIN_FACTOR if not np.isfinite(norm) else max(self.MIN_FACTOR, self.SAFETY * norm**-0.2)
            dt *= factor
            if dt < 1e-14 * max(1.0, abs(self.t_scale)):
                raise NumericalError(f"rk45 step size underflow (dt = {dt:.3e}); error norm {norm:.3e}")
        # accept: the new state is copied into state.Y (buffers keep their addresses for the graphs);
        # state.density etc. already belong to it (k7 was evaluated there)
        self.graphs.run("accept", self._accept_launches)
        scalars = self._read()
        self.dt_next = dt * factor
        return dt, scalars


INTEGRATORS = {"leapfrog": Leapfrog, "rk4": RK4, "rk45": RK45}
