"""Physics terms beyond the hydro pair loops, as a list the force model walks.

A term owns its per-particle arrays and says what it does at each point of a step:

    accumulate(F)          add its contribution to F = dY/dt (after the hydro forces)
    end_of_step(Y, dt)     once per step, after the step's last evaluation (device launches only;
                           dt is the one-element device array of the step just taken; row-local
                           launches go through the model's launcher, parallel.Launcher.row_launch,
                           so that they join the step's row segment)
    checkpoint_state()     name -> device array that a resumed run needs (io/checkpoint.py)
    energy()               its energy in internal units (host copy), or None

``ForceModel.rhs`` is grid -> density -> EOS -> [gradient pass] -> hydro forces -> for each term:
accumulate; ``ForceModel.end_of_step`` calls every term's end_of_step in list order; checkpoints
and diagnostics collect checkpoint_state() and energy() from the list. Terms that act inside the
pair loop (the viscosity form, artificial conductivity) are pair functions instead, in
kernels/pairs/ (docs/design.md: "How to add a term").

The terms here: the viscosity switch (per-particle alpha_i), the periodic box (wrap), and
self-gravity (warpsph.gravity.SelfGravity, which has the same four methods).
"""

from __future__ import annotations

import warp as wp

from .kernels import hydro
from .scheme import ViscositySwitchKind


class Term:
    """A term that does nothing at any point; subclasses override what they need."""

    def accumulate(self, F: wp.array) -> None:
        pass

    def end_of_step(self, Y: wp.array, dt: wp.array) -> None:
        pass

    def checkpoint_state(self) -> dict:
        return {}

    def energy(self) -> float | None:
        return None


class ViscositySwitch(Term):
    """Per-particle viscosity coefficients alpha_i advanced once per step (Morris & Monaghan
    1997 or Cullen & Dehnen 2010; kernels/hydro.morris_monaghan_update, cullen_dehnen_update). The force loop reads
    alpha_i and writes div v_i and v_signal_i into this term's arrays."""

    def __init__(self, scheme, state, viscosity, div_v_old: wp.array, limiter: wp.array, launcher):
        """``viscosity``: params.ViscosityParams; ``launcher``: the model's parallel.Launcher (the
        update is a row-local launch)."""
        s, n = state.scalar, state.count
        self.state = state
        self.launcher = launcher
        self.kind = scheme.switch
        self.support = s(scheme.support)
        self.alpha_max = s(viscosity.alpha)
        self.alpha_min = s(viscosity.alpha_min)
        self.decay = s(viscosity.decay)
        self.alpha = wp.full(n, self.alpha_max, dtype=s, device=state.device)
        self.div_v = state.zeros()
        self.v_signal = state.zeros()
        self.div_v_old = div_v_old  # div v of the previous step (shared with the gradient pass)
        self.limiter = limiter  # Cullen & Dehnen limiter (1 without the gradient pass)
        self.particle_steps = None

    def use_particle_steps(self, steps: wp.array) -> None:
        """Individual time steps: advance alpha_i over steps[i], the step of particle i that ended
        at the substep (0 where it goes on), instead of the global step."""
        self.particle_steps = steps

    def end_of_step(self, Y, dt):
        st = self.state
        # the step each particle advances over: dt[0] for all (stride 0), or its own (stride 1)
        steps, stride = (dt, 0) if self.particle_steps is None else (self.particle_steps, 1)
        if self.kind is ViscositySwitchKind.MORRIS_MONAGHAN:
            kernel = hydro.morris_monaghan_update
            inputs = [steps, stride, self.div_v, st.sound_speed, st.smoothing_length,
                      self.alpha_min, self.alpha_max, self.decay]
        else:
            kernel = hydro.cullen_dehnen_update
            inputs = [steps, stride, self.div_v, self.limiter, self.v_signal, st.smoothing_length,
                      self.alpha_min, self.alpha_max, self.decay, self.support]
        self.launcher.row_launch(kernel, inputs=inputs, outputs=[self.alpha, self.div_v_old])

    def checkpoint_state(self):
        return {"ViscosityAlpha": self.alpha, "VelocityDivergence": self.div_v_old}


class PeriodicBox(Term):
    """Positions wrapped back into the periodic box after every step: along each axis a with
    period_a > 0, x_a into [box_lo_a, box_lo_a + period_a); open axes (period 0) are left alone.
    The 1-D tube with its mirror image is periodic along x only, the 3-D Sod box along x, y, z."""

    def __init__(self, state, box_lo: tuple, period: tuple, launcher):
        """``launcher``: the model's parallel.Launcher (the wrap is a row-local launch)."""
        self.state = state
        self.launcher = launcher
        self.box_lo, self.period = state.vector(*box_lo), state.vector(*period)

    def end_of_step(self, Y, dt):
        self.launcher.row_launch(hydro.wrap_positions, inputs=[Y, self.box_lo, self.period])
