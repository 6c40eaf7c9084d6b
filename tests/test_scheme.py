"""HydroScheme (warpsph.config.scheme) and the pair kernels generated for it (warpsph.kernels.pairs):
the scheme reads the resolved scene, is frozen, and its kernels are made once per scheme and
precision; a scene needs two kernels (density, forces), three with a gradient pass."""

import dataclasses

import pytest
import warp as wp
from conftest import SCENES

from warpsph.config.params import Params
from warpsph.config.scene import load_scene
from warpsph.config.scheme import HydroScheme
from warpsph.model.force_model import SchemeKernels


def test_scheme_of_sod_best():
    scene = load_scene(SCENES / "sod_best.yaml")
    scheme = HydroScheme.from_params(Params.from_scene(scene), 800, scene.dimension)
    assert scheme.adaptive_h and scheme.fast_h and scheme.switch == 1 and not scheme.balsara
    assert scheme.period == pytest.approx((2.4, 0.0, 0.0)) and scheme.box_lo == pytest.approx((-0.6, 0.0, 0.0))
    assert scheme.reach and scheme.levels == 0 and not scheme.marks  # 1-D: reach from bins
    assert not scheme.conductivity and not scheme.zeta and not scheme.velocity_gradients
    with pytest.raises(dataclasses.FrozenInstanceError):
        scheme.switch = 0


def test_kernels_made_once_per_scheme_and_as_many_as_the_scheme_needs():
    tube = load_scene(SCENES / "sod.yaml")
    a = SchemeKernels(HydroScheme.from_params(Params.from_scene(tube), 400, 1), wp.float64)
    b = SchemeKernels(HydroScheme.from_params(Params.from_scene(tube), 400, 1), wp.float64)
    assert a.forces is b.forces and a.density is b.density  # cached per (scheme, precision)
    assert len(a.all()) == 2
    assert SchemeKernels(HydroScheme.from_params(Params.from_scene(tube), 400, 1), wp.float32).forces is not a.forces
    # the Balsara factor in 3-D adds the gradient pass, and its force kernel is another one
    balsara = tube.with_overrides({"hydro.viscosity.balsara": True})
    c = SchemeKernels(HydroScheme.from_params(Params.from_scene(balsara), 400, 3), wp.float64)
    assert len(c.all()) == 3 and c.forces is not a.forces
