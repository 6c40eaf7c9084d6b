"""Building a force model on arbitrary particles, for tests that compare with brute force."""

import numpy as np
import warp as wp
from conftest import SCENES

from warpsph.config.params import Params
from warpsph.config.scene import load_scene
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState


def force_model(positions, velocities, masses, energy, h, dimension, overrides=None, scene="sod.yaml"):
    """A ForceModel over the given particles (float64, CPU), with a tube scene's gas settings."""
    scene = load_scene(SCENES / scene, overrides or {})
    n = len(masses)
    init = InitialParticles(
        positions=np.asarray(positions, dtype=float),
        velocities=np.asarray(velocities, dtype=float),
        masses=np.asarray(masses, dtype=float),
        internal_energy=np.asarray(energy, dtype=float),
        smoothing_length=np.broadcast_to(np.asarray(h, dtype=float), (n,)).copy(),
        particle_id=np.arange(n),
    )
    state = ParticleState(init, dimension, "float64", "cpu")
    return ForceModel(Params.from_scene(scene), state), state


def evaluate(model, state):
    model.rhs(state.Y, state.F)
    wp.synchronize()
    return state.F.numpy(), state.density.numpy(), state.pressure.numpy()


def stop_at(step_wanted):
    """A should_stop callback that asks to stop once ``step_wanted`` steps have been polled."""
    count = {"n": 0}

    def should_stop():
        count["n"] += 1
        return "SIGINT" if count["n"] == step_wanted else None

    return should_stop
