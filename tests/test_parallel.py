"""Split pair loops (parallel.py) and the 3-D neighbour reach / h-level grids (neighbours.py).

Both only change how the pairs are found and which host thread computes a particle, never the
terms: a run on two threads is bitwise identical to one on one thread, and the reach / level
query finds exactly the pairs of a query out to the global support 2 h_max.
"""

import numpy as np
import pytest
import warp as wp
from conftest import SCENES
from helpers import evaluate, force_model

import warpsph
from warpsph.config.params import Params
from warpsph.model import parallel
from warpsph.model.force_model import ForceModel


def halo_cloud(seed=3):
    """A dense Gaussian core inside a sparse halo: adaptive h spans a factor of about 30."""
    rng = np.random.default_rng(seed)
    core = rng.normal(0.0, 0.3, (1200, 3))
    direction = rng.normal(size=(400, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    halo = direction * rng.uniform(1.0, 6.0, 400)[:, None] ** 1.0
    x = np.vstack([core, halo]) - 2.0  # negative coordinates as well
    n = len(x)
    v = rng.normal(0.0, 0.3, (n, 3))
    e = rng.uniform(1.0, 2.0, n)
    m = np.full(n, 1.0 / n)
    return x, v, m, e


ADAPTIVE = {"hydro.smoothing.mode": "adaptive", "hydro.smoothing.eta": 1.2, "hydro.viscosity.sound_speed": "adiabatic"}


def adaptive_model(x, v, m, e, reach=True):
    old = ForceModel.REACH, ForceModel.LEVELS_ABOVE
    ForceModel.REACH, ForceModel.LEVELS_ABOVE = reach, 0
    try:
        model, state = force_model(x, v, m, e, 0.3, 3, ADAPTIVE)
        for _ in range(3):  # converge h from the guess (each pass starts from the last h)
            evaluate(model, state)
        model.refit_grid()  # cells and levels from the converged h
        return model, state, evaluate(model, state)
    finally:
        ForceModel.REACH, ForceModel.LEVELS_ABOVE = old


def test_reach_is_an_upper_bound_on_every_reaching_h():
    """reach_i >= h_j for every j whose support 2 h_j contains x_i (O(N^2) check), and the
    bound is tight where it matters: reach_i = that maximum (or h_i) exactly, because the
    density passes mark with the final h (the marks of a Newton trial h can only raise it)."""
    x, v, m, e = halo_cloud()
    model, state, _ = adaptive_model(x, v, m, e)
    h = state.smoothing_length.numpy()
    reach = model.fields.reach.numpy()
    r = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    reaching = np.where(r < 2.0 * h[None, :], h[None, :], 0.0).max(axis=1)
    exact = np.maximum(h, reaching)
    assert np.all(reach >= exact)
    assert np.median(reach / exact) == pytest.approx(1.0, abs=1e-6)


def test_level_grids_find_the_pairs_of_the_full_query():
    """h spans more than the five levels' factor 16 (the open top level is used): the forces
    with the reach bound and the level grids equal those of one query out to 2 h_max for every
    particle. The two sum the same terms in another order (and the density's candidates come in
    another order, so h converges to other last bits): relative 1e-10 of the largest term."""
    x, v, m, e = halo_cloud()
    model, state, (F, rho, _) = adaptive_model(x, v, m, e)
    h = state.smoothing_length.numpy()
    caps = model.grid.levels.caps.numpy()
    assert model.scheme.levels == 5 and h.max() > caps[3], (h.max(), caps)
    groups = model.grid.levels.groups.numpy()
    assert set(np.unique(groups)) == {0, 1, 2, 3, 4}
    _, _, (F_full, rho_full, _) = adaptive_model(x, v, m, e, reach=False)
    assert np.allclose(rho, rho_full, rtol=1e-10, atol=0)
    for col in range(3, 7):
        scale = np.abs(F_full[:, col]).max()
        assert np.max(np.abs(F[:, col] - F_full[:, col])) < 1e-10 * scale, col


def _run(scene_file, threads, monkeypatch, overrides):
    from warpsph.model import reduction

    monkeypatch.setattr(parallel, "SPLIT_ABOVE", 0)
    monkeypatch.setattr(ForceModel, "LEVELS_ABOVE", 0)  # the reach marks and level grids too
    # row segments are split in whole reduction chunks: small chunks split them at these sizes
    # (the same chunks on one thread: the runs' reductions fold in the same order)
    monkeypatch.setattr(reduction, "CHUNK", 64)
    monkeypatch.setenv("WARPSPH_THREADS", str(threads))
    scene = warpsph.load_scene(SCENES / scene_file, overrides)
    parts = []
    original = parallel.Launcher.__init__

    def record(self, *args, **kwargs):
        original(self, *args, **kwargs)
        parts.append(self.parts)

    monkeypatch.setattr(parallel.Launcher, "__init__", record)
    result = warpsph.run(scene)
    assert parts and set(parts) == {threads}
    return result


@pytest.mark.parametrize(
    "scene_file, overrides",
    [
        (
            "sod_best.yaml",
            {"time.t_end": 0.02, "time.output_interval": 0.02, "output.vtk": False, "output.snapshots": False},
        ),
        (
            "collision.yaml",
            {
                "initial.bodies": [{"particles": 300}, {"particles": 300}],
                "initial.relax.dynamical_times": 0,
                "initial.relax.cache": False,
                "initial.separation": 1.3e8,
                "gravity.method": "tree",
                "time.t_end": 400.0,
                "time.output_interval": 400.0,
                "output.vtk": False,
                "output.snapshots": False,
                "render.movie": False,
                "render.stills": False,
            },
        ),
        (
            "collision.yaml",
            {
                "initial.bodies": [{"particles": 150}, {"particles": 150}],
                "initial.relax.dynamical_times": 0,
                "initial.relax.cache": False,
                "initial.separation": 1.3e8,
                "gravity.method": "direct",
                "time.t_end": 400.0,
                "time.output_interval": 400.0,
                "output.vtk": False,
                "output.snapshots": False,
                "render.movie": False,
                "render.stills": False,
            },
        ),
        (  # individual steps with pairwise kicks: the halo marks and the pair-kick gather
            "collision.yaml",
            {
                "initial.bodies": [{"particles": 300}, {"particles": 300}],
                "initial.relax.dynamical_times": 0,
                "initial.relax.cache": False,
                "initial.separation": 1.3e8,
                "gravity.method": "direct",
                "integrator.timesteps": "individual",
                "integrator.hydro_kicks": "pairwise",
                "time.t_end": 400.0,
                "time.output_interval": 400.0,
                "output.vtk": False,
                "output.snapshots": False,
                "render.movie": False,
                "render.stills": False,
            },
        ),
    ],
)
def test_two_threads_change_no_bit(scene_file, overrides, monkeypatch):
    """The same run on one and on two host threads (pair loops split into interleaved blocks,
    row segments into ranges of rows, each part replayed from its own captured graph): every
    array bitwise equal. The collision uses tree gravity and adaptive h (reach marks in
    per-thread rows, level grids)."""
    one = _run(scene_file, 1, monkeypatch, overrides)
    two = _run(scene_file, 2, monkeypatch, overrides)
    assert one.summary["steps"] == two.summary["steps"] > 3
    for key in ("positions", "velocities", "density", "internal_energy", "smoothing_length"):
        assert np.array_equal(one.final[key], two.final[key]), key


def test_cell_ordered_copies_change_no_bit(monkeypatch):
    """The cell-ordered copies (neighbours.NeighbourGrid, used from CELL_ORDER_ABOVE particles
    on) only change where the candidates are read from: a collision with them forced on is
    bitwise the run without them (adaptive h, level grids, tree gravity, two threads)."""
    from warpsph.model import neighbours

    overrides = {
        "initial.bodies": [{"particles": 300}, {"particles": 300}],
        "initial.relax.dynamical_times": 0,
        "initial.relax.cache": False,
        "initial.separation": 1.3e8,
        "gravity.method": "tree",
        "time.t_end": 400.0,
        "time.output_interval": 400.0,
        "output.vtk": False,
        "output.snapshots": False,
        "render.movie": False,
        "render.stills": False,
    }
    plain = _run("collision.yaml", 2, monkeypatch, overrides)
    monkeypatch.setattr(neighbours, "CELL_ORDER_ABOVE", 0)
    ordered = _run("collision.yaml", 2, monkeypatch, overrides)
    assert plain.summary["steps"] == ordered.summary["steps"] > 3
    for key in ("positions", "velocities", "density", "internal_energy", "smoothing_length"):
        assert np.array_equal(plain.final[key], ordered.final[key]), key


def test_thread_count_from_the_environment(monkeypatch):
    monkeypatch.setenv("WARPSPH_THREADS", "3")
    assert parallel.available_threads() == 3
    monkeypatch.setenv("WARPSPH_THREADS", "zero")
    with pytest.raises(ValueError, match="WARPSPH_THREADS"):
        parallel.available_threads()
    # below SPLIT_ABOVE particles, or on a GPU, a launch is not split
    monkeypatch.setenv("WARPSPH_THREADS", "2")
    assert parallel.Launcher("cpu", parallel.SPLIT_ABOVE - 1).parts == 1
    assert parallel.Launcher("cpu", parallel.SPLIT_ABOVE).parts == 2
    # ... counted in pair candidates: a 3-D gas (~380 per particle) or a direct gravity sum
    # (N - 1) is split from a few hundred particles on
    assert parallel.Launcher("cpu", 100, candidates=380).parts == 1
    assert parallel.Launcher("cpu", 300, candidates=380).parts == 2
    collision = warpsph.load_scene(SCENES / "collision.yaml")
    assert parallel.pair_candidates(Params.from_scene(collision), 600, 3) == 599
    tree = warpsph.load_scene(SCENES / "collision.yaml", {"gravity.method": "tree"})
    assert parallel.pair_candidates(Params.from_scene(tree), 600, 3) == parallel.CANDIDATES[3]
    assert (
        parallel.pair_candidates(Params.from_scene(warpsph.load_scene(SCENES / "sod.yaml")), 400, 1)
        == parallel.TUBE_CANDIDATES
    )


@pytest.mark.parametrize("fast", [False, True])
def test_zeta_from_the_density_pass_equals_its_own_pass(fast):
    """Adaptive softening: zeta_i = -h_i/(3 rho_i) sum_j m_j dphi(r_ij, h_i)/dh_i is summed by the
    density pass (the same pairs r < 2 h_i, at the final h). It equals the separate hash-grid
    pass of kernels/gravity.py to summation round-off (the same terms in the same order; the
    shape function s(R) is factored as -s(R)/h^2 outside the sum): relative 1e-12 of max |zeta|."""
    from warpsph.kernels import gravity as gk

    scene = warpsph.load_scene(
        SCENES / "planet.yaml",
        {
            "initial.bodies": [{"particles": 400}],
            "initial.relax.dynamical_times": 0,
            "initial.relax.cache": False,
            "hydro.smoothing.fast": fast,
        },
    )
    sim = warpsph.Simulation(scene)
    model, st = sim.model, sim.state
    model.rhs(st.Y, st.F)
    wp.synchronize()
    from_density = model.gravity.zeta.numpy().copy()
    separate = wp.zeros_like(model.gravity.zeta)
    n = st.count
    wp.launch(
        gk.gravity_zeta,
        dim=n,
        inputs=[0, 1, n, model.grid.id, st.points, st.mass, st.smoothing_length, st.density],
        outputs=[separate],
    )
    separate = separate.numpy()
    assert np.abs(separate).max() > 0
    assert np.max(np.abs(from_density - separate)) < 1e-12 * np.abs(separate).max()
