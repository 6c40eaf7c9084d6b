"""The viscosity switch: per-particle alpha_i advanced once per step (Morris & Monaghan 1997 or
Cullen & Dehnen 2010; kernels/hydro.morris_monaghan_update, cullen_dehnen_update)."""

from __future__ import annotations

from warpsph.config.scheme import ViscositySwitchKind
from warpsph.model.fields import Field

from ..kernels import hydro
from .base import Term


class ViscositySwitch(Term):
    """The force loop reads alpha_i (field ``alpha``) and writes div v_i and v_signal_i (fields
    ``div_v``, ``v_signal``); once per step this term advances alpha_i and keeps div v as the
    previous step's (``div_v_old``)."""

    name = "viscosity_switch"

    @classmethod
    def wanted(cls, params, scheme) -> bool:
        return scheme.switch is not ViscositySwitchKind.NONE

    @classmethod
    def fields(cls, params, scheme) -> list:
        return [Field("alpha", params.hydro.viscosity.alpha, checkpoint="ViscosityAlpha"), Field("v_signal")]

    def __init__(self, setup):
        st, s, f = setup.state, setup.state.scalar, setup.fields
        visc = setup.params.hydro.viscosity
        self.state = st
        self.launcher = setup.launcher
        self.kind = setup.scheme.switch
        self.support = s(setup.scheme.support)
        self.alpha_max = s(visc.alpha)
        self.alpha_min = s(visc.alpha_min)
        self.decay = s(visc.decay)
        self.alpha, self.div_v, self.v_signal = f.alpha, f.div_v, f.v_signal
        self.div_v_old = f.div_v_old  # div v of the previous step (shared with the gradient pass)
        self.limiter = f.gradient_limiter  # Cullen & Dehnen limiter (1 without the gradient pass)
        # individual time steps: alpha_i advances over the step of particle i that ended at the
        # substep (0 where it goes on), instead of the global step
        self.particle_steps = f.get("step_done")

    def end_of_step(self, Y, dt):
        st = self.state
        # the step each particle advances over: dt[0] for all (stride 0), or its own (stride 1)
        steps, stride = (dt, 0) if self.particle_steps is None else (self.particle_steps, 1)
        if self.kind is ViscositySwitchKind.MORRIS_MONAGHAN:
            kernel = hydro.morris_monaghan_update
            inputs = [
                steps,
                stride,
                self.div_v,
                st.sound_speed,
                st.smoothing_length,
                self.alpha_min,
                self.alpha_max,
                self.decay,
            ]
        else:
            kernel = hydro.cullen_dehnen_update
            inputs = [
                steps,
                stride,
                self.div_v,
                self.limiter,
                self.v_signal,
                st.smoothing_length,
                self.alpha_min,
                self.alpha_max,
                self.decay,
                self.support,
            ]
        self.launcher.row_launch(kernel, inputs=inputs, outputs=[self.alpha, self.div_v_old])
