"""The field container (warpsph/model/fields.py) and the term registry (warpsph/terms/).

What a checkpoint stores must stay what it stored before the container existed (old checkpoints
resume): the dataset names of every option set are compared with the rule of the code before it
(``datasets_before``). A term added to the registry is built, declared, evaluated and counted in
the energy without any edit of the force model, and the lazy entry of self-gravity keeps the
gravity modules out of a run without gravity.
"""

import subprocess
import sys

import numpy as np
import pytest
import warp as wp
from conftest import ROOT, SCENES

from warpsph import terms
from warpsph.config.params import Params
from warpsph.config.scene import load_scene
from warpsph.config.scheme import GravitySteps, ViscositySwitchKind
from warpsph.integrate.choice import make_integrator
from warpsph.model.fields import Field, Fields
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState

QUIET = {"output.vtk": False, "output.snapshots": False}


def particles(n: int, dimension: int, seed: int = 0) -> InitialParticles:
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 3))
    x[:, :dimension] = rng.uniform(0.0, 1.0, (n, dimension))
    return InitialParticles(x, np.zeros((n, 3)), np.full(n, 1.0 / n), np.ones(n), np.full(n, 0.3), np.arange(n))


def run_parts(file: str, overrides: dict, n: int = 40):
    scene = load_scene(SCENES / file, {**QUIET, **overrides})
    params = Params.from_scene(scene)
    state = ParticleState(particles(n, params.dimension), params.dimension, "float64", "cpu")
    model = ForceModel(params, state, internal={"G": 1.0} if params.gravity is not None else None)
    return params, state, model, make_integrator(model, params)


def datasets_before(params, scheme) -> set:
    """The checkpoint datasets beyond Y, F, h and mass as the code before the field container
    chose them (ForceModel.extra_state and the integrators' checkpoint_state)."""
    out = set()
    if scheme.switch is not ViscositySwitchKind.NONE:
        out |= {"ViscosityAlpha", "VelocityDivergence"}
    if scheme.velocity_gradients:
        out.add("VelocityDivergence")
    if scheme.individual:
        out |= {"TimeStepLimit", "Density", "Omega", "LastVelocityDivergence"}
        if scheme.zeta:
            out.add("Zeta")
        steps = GravitySteps.named(params.integrator.gravity_steps)
        if params.gravity is not None and steps in (GravitySteps.BLOCK, GravitySteps.SPLIT):
            out.add("GravityAcceleration")
        if scheme.velocity_gradients:
            out |= {"BalsaraFactor", "VelocityGradientLimiter"}
    return out


OPTION_SETS = [
    ("sod.yaml", {}),
    ("sod_best.yaml", {}),
    ("sod_best.yaml", {"integrator.timesteps": "individual", "integrator.method": "leapfrog"}),
    (
        "sod_best.yaml",
        {
            "hydro.viscosity.switch": "cullen_dehnen",
            "integrator.timesteps": "individual",
            "integrator.method": "leapfrog",
        },
    ),
    ("sod_3d.yaml", {}),
    ("sod_3d.yaml", {"hydro.viscosity.switch": "none", "hydro.viscosity.balsara": False}),
    ("sod_3d.yaml", {"hydro.viscosity.switch": "cullen_dehnen", "integrator.timesteps": "individual"}),
    ("sod_3d.yaml", {"integrator.timesteps": "individual", "integrator.hydro_kicks": "pairwise"}),
    ("planet.yaml", {}),
    ("planet.yaml", {"integrator.timesteps": "individual"}),
    ("planet.yaml", {"integrator.timesteps": "individual", "integrator.gravity_steps": "particle"}),
    ("planet.yaml", {"integrator.timesteps": "individual", "hydro.viscosity.switch": "cullen_dehnen"}),
]


@pytest.mark.parametrize("file, overrides", OPTION_SETS)
def test_checkpoint_datasets_are_those_before_the_container(file, overrides):
    params, state, model, _ = run_parts(file, overrides)
    stored = model.fields.checkpoint_arrays()
    assert set(stored) == datasets_before(params, model.scheme)
    # each dataset is the array the run evaluates with, one per particle row
    same = {"Density": state.density, "Omega": state.omega, "TimeStepLimit": state.dt_limit}
    f = model.fields
    same.update({"ViscosityAlpha": f.get("alpha"), "VelocityDivergence": f.get("div_v_old"), "Zeta": f.get("zeta")})
    for name, array in stored.items():
        assert array.shape[0] == state.count
        if same.get(name) is not None:
            assert array is same[name], name


@pytest.mark.parametrize("file, overrides", OPTION_SETS)
def test_an_option_that_is_off_has_no_array(file, overrides):
    """The fields exist exactly where an option reads them; the pair contexts get None otherwise."""
    params, state, model, _ = run_parts(file, overrides)
    s, f = model.scheme, model.fields
    switch = s.switch is not ViscositySwitchKind.NONE
    assert ("alpha" in f) == ("v_signal" in f) == switch
    assert ("halo" in f) == ("step_done" in f) == s.individual
    assert ("zeta" in f) == (params.gravity is not None and s.adaptive_h)
    assert ("reach" in f) == s.reach
    assert ("div_v" in f) == (switch or s.individual)
    assert ("balsara" in f) == (s.balsara or s.velocity_gradients)
    dens, force, grad = model.pair_contexts(state.Y)
    assert (force.alpha_particle is None) == (not switch) and (force.halo is None) == (not s.individual)
    assert (grad is None) == (not s.velocity_gradients)
    wanted = (("viscosity_switch", switch), ("periodic_box", s.periodic), ("gravity", params.gravity is not None))
    assert [t.name for t in model.terms] == [name for name, on in wanted if on]


def test_the_container_refuses_two_meanings_of_one_name():
    state = ParticleState(particles(8, 1), 1, "float64", "cpu")
    f = Fields(state)
    f.declare(Field("a", 2.0, checkpoint="A"), Field("a", 2.0, checkpoint="A"))  # the same twice: one array
    assert np.all(f.a.numpy() == 2.0) and list(f.checkpoint_arrays()) == ["A"]
    with pytest.raises(ValueError, match="'a' declared twice"):
        f.declare(Field("a", 1.0))
    with pytest.raises(ValueError, match="'A' has two writers"):
        f.keep("A", state.density)
    with pytest.raises(AttributeError, match="no field 'b'.*declared: a"):
        f.b  # noqa: B018
    assert f.get("b") is None


@wp.kernel
def _push(F: wp.array2d(dtype=wp.float64), a: wp.float64):
    i = wp.tid()
    F[i, 3] = F[i, 3] + a


class ConstantPush(terms.Term):
    """A test term: a uniform acceleration along x, with a field of its own and an energy."""

    name = "push"

    @classmethod
    def wanted(cls, params, scheme):
        return True

    @classmethod
    def fields(cls, params, scheme):
        return [Field("push_marks", 3.0, checkpoint="PushMarks")]

    def __init__(self, setup):
        self.state, self.marks = setup.state, setup.fields.push_marks

    def accumulate(self, F):
        wp.launch(_push, dim=self.state.count, inputs=[F, wp.float64(0.25)], device=self.state.device)

    def energy(self):
        return 1.5


@pytest.mark.parametrize("file", ["sod.yaml", "planet.yaml"])
def test_a_registered_term_needs_no_edit_of_the_force_model(monkeypatch, file):
    _, state, model, _ = run_parts(file, {})
    model.rhs(state.Y, state.F)
    before, energy_before = state.F.numpy().copy(), model.term_energy()
    monkeypatch.setattr(terms.registry, "TERMS", (*terms.registry.TERMS, ConstantPush))
    _, state, model, _ = run_parts(file, {})
    assert model.terms[-1].name == "push" and np.all(model.fields.push_marks.numpy() == 3.0)
    assert model.fields.checkpoint_arrays()["PushMarks"] is model.fields.push_marks
    model.rhs(state.Y, state.F)
    after = state.F.numpy()
    assert np.array_equal(np.delete(after, 3, axis=1), np.delete(before, 3, axis=1))
    assert np.allclose(after[:, 3] - before[:, 3], 0.25, rtol=0, atol=1e-12)
    assert model.term_energy() == pytest.approx(energy_before + 1.5, rel=1e-12)


def test_the_lazy_entry_imports_gravity_only_with_a_gravity_section():
    code = (
        "import sys\n"
        "from warpsph.config.params import Params\nfrom warpsph.config.scene import load_scene\n"
        "from warpsph.config.scheme import HydroScheme\n"
        "from warpsph.terms import wanted_terms\n"
        "for file, want in (('sod.yaml', []), ('sod_3d.yaml', ['ViscositySwitch', 'PeriodicBox'])):\n"
        "    p = Params.from_scene(load_scene(f'scenes/{file}'))\n"
        "    got = [c.__name__ for c in wanted_terms(p, HydroScheme.from_params(p, 100, p.dimension))]\n"
        "    assert got == want, got\n"
        "assert 'warpsph.terms.self_gravity' not in sys.modules and 'warpsph.kernels.gravity' not in sys.modules\n"
        "p = Params.from_scene(load_scene('scenes/planet.yaml'))\n"
        "assert [c.__name__ for c in wanted_terms(p, HydroScheme.from_params(p, 100, 3))] == ['SelfGravity']\n"
        "assert 'warpsph.terms.self_gravity' in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
