"""The time loop (warpsph.integrate.stepper.Stepper) on a stand-in integrator: targets are landed on
exactly, hooks are called where the module docstring says, a stop reason ends the loop where a
resumed loop can continue, and failures name step and time. The real integrators run through it
in every run and relaxation test (and tests/test_reference.py pins their results)."""

import math

import pytest
import warp as wp

from warpsph.errors import NumericalError
from warpsph.integrate.stepper import RefitEvery, Stepper

wp.init()  # the loop synchronises the (CPU) device after its steps


class _Model:
    device = "cpu"
    state = None

    def __init__(self):
        self.refits = 0

    def refit_grid(self):
        self.refits += 1


class _Integrator:
    """Suggests a fixed dt and takes every step it is given."""

    def __init__(self, dt):
        self.model = _Model()
        self.dt_next = dt
        self.taken = []

    def step(self, dt):
        self.taken.append(dt)
        return dt, {"bad": 0.0, "dt": self.dt_next}


def test_lands_on_every_target_and_calls_hooks_in_order():
    integ = _Integrator(0.3)
    events = []
    stepper = Stepper(
        integ,
        [1.0, 2.0],
        on_step=lambda t, dt: events.append(("step", t)),
        on_output=lambda t: events.append(("output", t)),
        on_checkpoint=lambda t: events.append(("checkpoint", t)),
    )
    assert stepper.run() is None
    # 0.3, 0.6, 0.9, then 0.1 to land on 1.0; 1.3, 1.6, 1.9, 0.1 to 2.0
    assert [round(dt, 12) for dt in integ.taken] == [0.3, 0.3, 0.3, 0.1, 0.3, 0.3, 0.3, 0.1]
    outputs = [t for kind, t in events if kind == "output"]
    assert outputs == [1.0, 2.0]  # exactly the targets, not an accumulated sum
    assert stepper.step == 8 and stepper.t == 2.0
    # after the first target: step, output, then the checkpoint hook; none after the last one
    k = events.index(("output", 1.0))
    assert events[k - 1] == ("step", 1.0) and events[k + 1] == ("checkpoint", 1.0)
    assert events[-2:] == [("step", 2.0), ("output", 2.0)]
    assert integ.model.refits == 2  # the run's policy: after each output


def test_refit_every_interval():
    integ = _Integrator(0.25)
    Stepper(integ, [2.0], refit=RefitEvery(0.5)).run()
    assert integ.model.refits == 4  # at t = 0.5, 1.0, 1.5, 2.0


def test_stop_reason_ends_the_loop_and_a_new_loop_continues():
    integ = _Integrator(0.25)
    calls = []
    stepper = Stepper(integ, [1.0, 2.0], should_stop=lambda: "SIGINT" if len(integ.taken) == 3 else None)
    assert stepper.run() == "SIGINT"
    assert stepper.step == 3 and stepper.t == pytest.approx(0.75) and stepper.next_target == 0
    rest = Stepper(
        integ, [1.0, 2.0], on_output=calls.append, t=stepper.t, step=stepper.step, next_target=stepper.next_target
    )
    assert rest.run() is None
    assert calls == [1.0, 2.0] and rest.step == 8


def test_failures_name_step_and_time():
    with pytest.raises(NumericalError, match=r"^step 5, t = 5: reached integrator.max_steps \(5\)$"):
        Stepper(_Integrator(1.0), [10.0], max_steps=5).run()
    with pytest.raises(NumericalError, match=r"^relaxation step 0, t = 0: the time step is nan"):
        Stepper(_Integrator(math.nan), [1.0], label="relaxation step").run()
