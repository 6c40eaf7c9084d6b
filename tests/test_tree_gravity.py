"""Tree gravity (warpsph/kernels/tree.py) against the direct sum (kernels/gravity.py).

The reference is the direct-sum kernel, itself tested against numpy in test_gravity.py; both run
through the same ForceModel (zero internal energy and viscosity, so F[:, 3:6] is gravity only).

Error bounds. The relative force error |a_tree - a_direct| / |a_direct| of the walk (quadrupoles,
group walks, opening test |x - com| > b_max / theta) was measured at this commit for theta =
0.3, 0.5, 0.7, 1.0 on the two distributions below (3000 particles): its median is 1.9-2.8e-3
theta^2 and its 99th percentile 0.6-2.0e-2 theta^2 (the theta^2 law holds to +-20 % over that
range). The tests bound them by 4e-3 theta^2 and 3e-2 theta^2 (margin >= 1.4). Total momentum
is not conserved exactly (a node acts on a particle, not the particle on the node): measured
|sum m a| / sum m |a| = 2e-6 .. 4.3e-4, growing like theta^2 (up to 4.3e-4 theta^2); bound
6e-4 theta^2.
"""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp
from test_gravity import _planet_like, clustered, evaluate
from test_planets import T_DYN, planet_scene

from warpsph.config.params import Params
from warpsph.config.scene import Scene, resolve
from warpsph.errors import SceneError
from warpsph.integrate.integrators import Leapfrog
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState
from warpsph.run import run
from warpsph.terms.self_gravity import TREE_ABOVE, resolve_method

THETAS = (0.3, 0.5, 0.7, 1.0)
MEDIAN_PER_THETA2 = 4e-3
P99_PER_THETA2 = 3e-2
MOMENTUM_PER_THETA2 = 6e-4


def scene_for(mode="constant", precision="float64", **gravity):
    raw = {
        "scene": {"precision": precision},
        "units": {"system": "SI"},
        "initial": {"kind": "planets", "bodies": [{}]},
        "hydro": {
            "smoothing": {"mode": mode, "length": 1.0, "tolerance": 1e-10, "max_iterations": 100},
            "viscosity": {"alpha": 0.0, "beta": 0.0},
        },
        "gravity": gravity,
        "time": {"t_end": 1.0, "output_interval": 1.0},
    }
    return Scene(resolve(raw))


def model_for(x, m, h, mode="constant", precision="float64", energy=None, **gravity):
    n = len(m)
    init = InitialParticles(
        positions=np.asarray(x, dtype=np.float64),
        velocities=np.zeros((n, 3)),
        masses=np.asarray(m, dtype=np.float64),
        internal_energy=np.zeros(n) if energy is None else energy,
        smoothing_length=np.broadcast_to(np.asarray(h, dtype=np.float64), (n,)).copy(),
        particle_id=np.arange(n),
    )
    state = ParticleState(init, 3, precision, "cpu")
    return ForceModel(Params.from_scene(scene_for(mode, precision, **gravity)), state, internal={"G": 1.0}), state


def relative_errors(a, ref):
    return np.linalg.norm(a - ref, axis=1) / np.linalg.norm(ref, axis=1)


def random_cloud(n=3000, seed=21):
    """A Plummer-like clump with a tenth of the particles spread 8x wider, masses 0.5-2 (x 1/n),
    fixed h 0.02-0.2 (many softened pairs in the core, mixed h_i, h_j)."""
    rng = np.random.default_rng(seed)
    return clustered(n, seed), rng.uniform(0.5, 2.0, n) / n, rng.uniform(0.02, 0.2, n), "constant"


def planet(n=3000, seed=5):
    """A sampled n = 2.5 polytrope (jittered), adaptive h: the correction terms are on."""
    return (*_planet_like(n, seed), "adaptive")


@pytest.fixture(scope="module", params=["random_cloud", "planet"])
def case(request):
    x, m, h, mode = {"random_cloud": random_cloud, "planet": planet}[request.param]()
    a_ref, pot_ref, h_ref = evaluate(*model_for(x, m, h, mode, method="direct"))
    return request.param, x, m, h, mode, a_ref, pot_ref, h_ref


# --------------------------------------------------------------------------- accuracy


def test_force_errors_within_theta_bounds(case):
    """Median and 99th-percentile relative errors below c theta^2 (module docstring), growing
    with theta; the potential (hence E_grav) is closer still."""
    name, x, m, h, mode, a_ref, pot_ref, _ = case
    medians = []
    for theta in THETAS:
        a, pot, _ = evaluate(*model_for(x, m, h, mode, method="tree", opening_angle=theta))
        err = relative_errors(a, a_ref)
        median, p99 = np.median(err), np.percentile(err, 99)
        assert median <= MEDIAN_PER_THETA2 * theta**2, (name, theta, median)
        assert p99 <= P99_PER_THETA2 * theta**2, (name, theta, p99)
        assert np.max(np.abs(pot - pot_ref) / np.abs(pot_ref)) <= 3e-3 * theta**2, (name, theta)
        medians.append(median)
    assert medians == sorted(medians)
    # the default theta (0.5) meets the target, median <= 1e-3 (measured 7.3e-4 for the
    # cloud, 6.2e-4 for the planet)
    assert medians[1] <= 1e-3


def test_theta_to_zero_is_the_direct_sum(case):
    """With every node opened the tree sums the same pairs with the same pair functions
    (softening, correction): equal to round-off (different summation order only)."""
    name, x, m, h, mode, a_ref, pot_ref, _ = case
    a, pot, _ = evaluate(*model_for(x, m, h, mode, method="tree", opening_angle=1e-6))
    assert np.max(relative_errors(a, a_ref)) <= 1e-12, name
    assert np.max(np.abs(pot - pot_ref) / np.abs(pot_ref)) <= 1e-12, name


def test_momentum_non_conservation_bounded(case):
    name, x, m, h, mode, *_ = case
    for theta in THETAS:
        a, _, _ = evaluate(*model_for(x, m, h, mode, method="tree", opening_angle=theta))
        imbalance = np.linalg.norm(np.sum(m[:, None] * a, axis=0)) / np.sum(m * np.linalg.norm(a, axis=1))
        assert imbalance <= MOMENTUM_PER_THETA2 * theta**2, (name, theta, imbalance)


def test_softened_pairs_are_exact():
    """1. Every pair within 2 max(h_i, h_j) (h >= 1.01 in a unit ball): nothing may be
    approximated even at theta = 1, where the opening angle alone would accept most nodes.
    2. Two clumps 3 apart, one particle in each with h = 3 (R = r/h about 1 for the other clump,
    where the softened force is 37 % below Newton's): as a sink it must see the far clump through exact pairs (its own h
    opens the nodes), as a source it must be seen exactly by the far clump (the node h_max opens its node)."""
    rng = np.random.default_rng(3)
    n = 400
    x = rng.standard_normal((n, 3))
    x /= np.maximum(1.0, np.linalg.norm(x, axis=1))[:, None]
    m = rng.uniform(0.5, 2.0, n) / n
    h = rng.uniform(1.01, 1.5, n)
    a_ref, pot_ref, _ = evaluate(*model_for(x, m, h, method="direct"))
    a, pot, _ = evaluate(*model_for(x, m, h, method="tree", opening_angle=1.0))
    assert np.max(relative_errors(a, a_ref)) <= 1e-12
    assert np.max(np.abs(pot - pot_ref) / np.abs(pot_ref)) <= 1e-12

    # A: a clump of 300 (h = 0.05), one particle with half its mass and h = 3;
    # B: 300 probes of negligible mass 3 away (h = 0.01), one with h = 3
    half = 300
    A = 0.1 * rng.standard_normal((half, 3))
    B = 0.1 * rng.standard_normal((half, 3)) + np.array([3.0, 0.0, 0.0])
    x = np.concatenate([A, B])
    m = np.concatenate([np.full(half, 0.5 / (half - 1)), np.full(half, 1e-12)])
    h = np.concatenate([np.full(half, 0.05), np.full(half, 0.01)])
    big = [7, half + 11]
    h[big] = 3.0
    m[7] = 0.5
    assert np.all(np.linalg.norm(B - A[7], axis=1) < 4.0) and np.all(np.linalg.norm(A - B[11], axis=1) < 4.0)
    a_ref, _, _ = evaluate(*model_for(x, m, h, method="direct"))
    h_newton = h.copy()
    h_newton[7] = 0.05  # the same masses with the heavy particle's pairs with B Newtonian
    a_newton, _, _ = evaluate(*model_for(x, m, h_newton, method="direct"))
    missed = relative_errors(a_newton, a_ref)[half:]
    for theta in (0.5, 1.0):
        a, _, _ = evaluate(*model_for(x, m, h, method="tree", opening_angle=theta))
        err = relative_errors(a, a_ref)
        # the large-h particles see everything through exact pairs
        assert np.max(err[big]) <= 1e-12, err[big]
        # the probes see the heavy particle's softened field exactly (its node is opened for
        # them through the node's h_max): their error is far below what missing it would give
        assert np.all(err[half:] <= 1e-3 * missed), (theta, np.max(err[half:] / missed))
    assert np.min(missed) > 0.05  # missing it would be a 7-11 % error


def test_edge_cases_one_two_and_coincident_particles():
    a, pot, _ = evaluate(*model_for(np.zeros((1, 3)), np.array([1.0]), 0.1, method="tree"))
    assert np.all(a == 0.0) and pot[0] == 0.0
    x = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]])
    m = np.array([3.0, 0.7])
    a, pot, _ = evaluate(*model_for(x, m, 0.5, method="tree"))
    assert a[0, 0] == pytest.approx(0.7 / 25, rel=1e-14) and a[1, 0] == pytest.approx(-3.0 / 25, rel=1e-14)
    assert pot[0] == pytest.approx(-0.7 / 5, rel=1e-14)
    # identical Morton keys (coincident particles) and a particle far outside the rest
    rng = np.random.default_rng(9)
    x = np.concatenate([np.zeros((50, 3)), rng.standard_normal((200, 3)), [[1e4, 0, 0]]])
    m = np.full(len(x), 1.0 / len(x))
    a_ref, _, _ = evaluate(*model_for(x, m, 0.05, method="direct"))
    a, _, _ = evaluate(*model_for(x, m, 0.05, method="tree", opening_angle=1e-6))
    assert np.max(np.abs(a - a_ref)) <= 1e-12 * np.max(np.abs(a_ref))
    assert np.all(a[:50] == a[0])


def test_walk_variants_and_float32():
    """group_size 1 (a walk per particle, the GPU form) is less accurate at equal theta (its
    opening test is the plain per-particle one; measured median 1.06e-3, 99 % 5.9e-3 at 0.5);
    large groups with leaf_size 1 more accurate (1.5e-4, 1.6e-3); float32 equals float64 to
    its round-off (the tree error dominates: 5.84e-4 both)."""
    x, m, h, mode = planet(2000, 8)
    a_ref, _, _ = evaluate(*model_for(x, m, h, mode, method="direct"))
    for kwargs, precision, median_bound, p99_bound in (
        ({"group_size": 1}, "float64", 1.5e-3, 8e-3),
        ({"leaf_size": 1, "group_size": 64}, "float64", 2.5e-4, 2.5e-3),
        ({}, "float32", 8e-4, 7e-3),
    ):
        a, _, _ = evaluate(*model_for(x, m, h, mode, precision, method="tree", **kwargs))
        err = relative_errors(a, a_ref)
        assert np.median(err) <= median_bound, (kwargs, precision, np.median(err))
        assert np.percentile(err, 99) <= p99_bound, (kwargs, precision, np.percentile(err, 99))


# --------------------------------------------------------------------------- in a run


def test_captured_step_replays_the_tree_build():
    """The step graph (radix sort included) replayed gives bit for bit the directly launched
    steps, with particles streaming fast enough (cold gas: gravity only) that the Morton order
    changes every step."""
    x, m, h, _ = planet(1500, 2)
    velocities = 2.0 * np.random.default_rng(4).standard_normal((len(m), 3))
    results = []
    for graphs in (False, True):
        model, state = model_for(x, m, h, "adaptive", method="tree")
        Y = state.Y.numpy()
        Y[:, 3:6] = velocities
        state.Y.assign(Y)
        integ = Leapfrog(model, Params.from_scene(scene_for("adaptive", method="tree")).integrator)
        integ.graphs.enabled = graphs
        integ.start()
        orders = []
        for _ in range(4):
            _, scalars = integ.step(0.01)
            assert scalars["bad"] == 0.0
            orders.append(model.gravity.tree.order.numpy()[: len(m)].copy())
        results.append((state.Y.numpy(), state.F.numpy(), model.gravity.potential.numpy(), len(integ.graphs.graphs)))
        assert all(not np.array_equal(a, b) for a, b in zip(orders, orders[1:]))
    assert results[0][3] == 0 and results[1][3] == 1
    for a, b in zip(results[0][:3], results[1][:3]):
        assert np.array_equal(a, b)


def test_planet_energy_conserved_with_the_tree(tmp_path):
    """500 particles (tree forced), relaxed 1 t_dyn, then 3 t_dyn undamped: |dE| / |E_grav| within
    the issue's 1e-3 (measured 2.3e-5; the direct sum gives the same order)."""
    scene = planet_scene(tmp_path, bodies=[{"particles": 500}], relax_times=1.0, t_end=3 * T_DYN)
    scene = scene.with_overrides({"gravity.method": "tree"})
    result = run(scene)
    d = result.diagnostics
    Eg = abs(d[0]["gravitational_energy"])
    worst = max(abs(r["total_energy"] - d[0]["total_energy"]) for r in d) / Eg
    assert worst <= 1e-3, worst
    assert result.summary["steps"] > 100


# --------------------------------------------------------------------------- scene keys


def test_auto_picks_direct_for_small_n_and_keys_are_validated():
    assert resolve_method("auto", TREE_ABOVE - 1) == "direct"
    assert resolve_method("auto", TREE_ABOVE) == "tree"
    assert resolve_method("direct", 10**6) == "direct" and resolve_method("tree", 2) == "tree"
    x, m, h, mode = planet(300, 1)
    model, _ = model_for(x, m, h, mode)
    assert model.gravity.method == "direct" and model.gravity.tree is None
    defaults = scene_for()["gravity"]
    assert defaults["method"] == "direct" and defaults["opening_angle"] == 0.5
    for key, value, words in (
        ("opening_angle", 0.0, "must be > 0"),
        ("opening_angle", 1.5, "must be <= 1"),
        ("method", "fmm", "expected one of auto, direct, tree"),
        ("leaf_size", 0, "must be >= 1"),
        ("group_size", 2.5, "expected an integer"),
    ):
        with pytest.raises(SceneError, match=words) as info:
            scene_for(**{key: value})
        assert f"gravity.{key}" in str(info.value)


# --------------------------------------------------------------------------- CUDA (skipped without)


@pytest.mark.skipif(
    not any(d.is_cuda for d in wp.get_devices()), reason="needs a CUDA device (Warp sees none on this machine)"
)
def test_tree_on_cuda_within_the_cpu_bounds_and_captured():
    """The same kernels on a GPU: group_size 1 (a walk per particle) and the default, against the
    CPU direct sum, within the CPU's bounds; a captured step on the GPU equals direct launches."""
    x, m, h, mode = planet(3000, 5)
    a_ref, _, _ = evaluate(*model_for(x, m, h, mode, method="direct"))
    for group in (1, 16):
        n = len(m)
        init = InitialParticles(x, np.zeros((n, 3)), m, np.zeros(n), h, np.arange(n))
        state = ParticleState(init, 3, "float64", "cuda:0")
        model = ForceModel(
            Params.from_scene(scene_for(mode, method="tree", group_size=group)), state, internal={"G": 1.0}
        )
        model.rhs(state.Y, state.F)
        wp.synchronize()
        err = relative_errors(state.F.numpy()[:, 3:6], a_ref)
        bound = 1.5e-3 if group == 1 else MEDIAN_PER_THETA2 * 0.25
        assert np.median(err) <= bound, (group, np.median(err))
    Y0 = state.Y.numpy().copy()
    finals = []
    for graphs in (False, True):
        state.Y.assign(Y0)
        integ = Leapfrog(model, Params.from_scene(scene_for(mode, method="tree")).integrator)
        integ.graphs.enabled = graphs
        integ.start()
        for _ in range(3):
            integ.step(1e-3)
        finals.append(state.Y.numpy().copy())
    assert np.array_equal(finals[0], finals[1])
