"""Named option codes (warpsph.config.scheme) and the row kernels generated per option set
(kernels/timebins.py): every choice a scene key allows has its code, and no code lacks a choice;
the kernels are made once per option set and precision."""

import itertools

import pytest
import warp as wp

from warpsph.config.scene import SCHEMA
from warpsph.config.scheme import (
    ConductivitySignal,
    GravitySteps,
    HydroKicks,
    SmoothingMode,
    TimeSteps,
    ViscosityForm,
    ViscositySwitchKind,
)
from warpsph.kernels.timebins import BinOptions, timebin_kernels

OPTION_KEYS = {
    "hydro.viscosity.form": ViscosityForm,
    "hydro.viscosity.switch": ViscositySwitchKind,
    "hydro.conductivity.signal": ConductivitySignal,
    "hydro.smoothing.mode": SmoothingMode,
    "integrator.timesteps": TimeSteps,
    "integrator.gravity_steps": GravitySteps,
    "integrator.hydro_kicks": HydroKicks,
}


def _schema_key(path: str):
    node = SCHEMA
    for name in path.split("."):
        node = node.keys[name]
    return node


@pytest.mark.parametrize("path", sorted(OPTION_KEYS))
def test_every_choice_of_a_key_has_one_code(path):
    codes = OPTION_KEYS[path]
    choices = _schema_key(path).choices
    assert set(codes.choices()) == set(choices), path
    assert len({int(c) for c in codes}) == len(codes)  # distinct codes
    for name in choices:
        assert codes.named(name).name.lower() == name
    with pytest.raises(KeyError):
        codes.named("no_such_choice")


def test_time_bin_kernels_are_made_once_per_option_set_and_precision():
    """Building a kernel does not compile it, so every option set is cheap to check here."""
    made = {}
    for flags in itertools.product((False, True), repeat=4):
        for dim in (1, 2, 3):
            options = BinOptions(*flags, dimension=dim)
            k = timebin_kernels(options, wp.float64)
            assert k is timebin_kernels(BinOptions(*flags, dimension=dim), wp.float64)
            assert k.predict.module.name.endswith(options.tag)
            made[options] = k
    kernels = [k.predict for k in made.values()]
    assert len({id(k) for k in kernels}) == len(made)
    # one module per option set: all of a set's kernels share it, and another precision has its own
    one = next(iter(made))
    assert {k.module for k in vars(made[one]).values()} == {made[one].predict.module}
    assert timebin_kernels(one, wp.float32).predict.module is not made[one].predict.module
