"""The 3-D verification scenes (Sedov-Taylor blast, Evrard collapse, Sod in a periodic box) at
small N, and the periodic box they need: neighbour sums against brute force across every
periodic axis, the wrap, and the checks on the box's shape. Figures in the docstrings were
measured at this commit (docs/verification-3d.md has the larger runs)."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp
from conftest import SCENES

import warpsph
from warpsph.config import preflight
from warpsph.config.params import Params
from warpsph.config.scene import load_scene
from warpsph.config.scheme import HydroScheme
from warpsph.errors import SceneError
from warpsph.initial.sod_box import sod_box_layout
from warpsph.kernels import hydro
from warpsph.model.force_model import ForceModel
from warpsph.model.neighbours import NeighbourGrid
from warpsph.model.state import InitialParticles, ParticleState
from warpsph.studies.report import spherical_metrics
from warpsph.verify.spherical_errors import kinetic_energy_split

QUIET = {"output.vtk": False, "output.snapshots": False}


def cubic_w3(r, h):
    """3-D M4 cubic spline in numpy (independent of the Warp functions)."""
    q = r / h
    f = np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    return f / (np.pi * h**3)


# --------------------------------------------------------------------------- periodic box


def periodic_box_model(n=2400, seed=1):
    """A disordered gas in the box [-0.4, 0.4) x [0, 0.4)^2, periodic along every axis, masses
    differing by 8x between its halves (h by 2x: the h-level grids are in use), random velocities
    and energies: nothing symmetric, so conservation can only come from the pair forms. 2400
    particles: above the cell-ordered copy's and the level grids' thresholds."""
    rng = np.random.default_rng(seed)
    period = np.array([0.8, 0.4, 0.4])
    lo = np.array([-0.4, 0.0, 0.0])
    x = lo + rng.uniform(0.0, 1.0, (n, 3)) * period
    m = np.where(x[:, 0] < 0.0, 1.0, 0.125) * period.prod() / n
    init = InitialParticles(
        x, rng.normal(0.0, 0.3, (n, 3)), m, rng.uniform(1.0, 3.0, n), np.full(n, 0.05), np.arange(n)
    )
    state = ParticleState(init, 3, "float64", "cpu")
    model = ForceModel(
        Params.from_scene(load_scene(SCENES / "sod_3d.yaml", QUIET)),
        state,
        internal={"periodic_box": (tuple(lo), tuple(period))},
    )
    return model, state, period


def test_triply_periodic_sums_equal_brute_force_minimum_image():
    """The hash grid (dims_a x cell = P_a on every axis) and the level grids find every
    neighbour across each face of the box: density equals the brute-force minimum-image sum over
    all particles to 1e-12 (600 of them checked; h from the adaptive iteration), some of those pairs cross the y and z
    faces, and total momentum and energy rates vanish to 1e-13 of the sums of magnitudes (a pair found from one
    side only would break both)."""
    model, state, period = periodic_box_model()
    assert model.scheme.levels > 0 and model.grid.cell_ordered
    for axis in range(3):
        assert model.grid.dims[axis] * model.grid.cell_size == pytest.approx(period[axis], rel=1e-12)
        for dims, cell in zip(model.grid.levels.shapes, model.grid.levels.cells):
            assert dims[axis] * cell == pytest.approx(period[axis], rel=1e-12)
    model.rhs(state.Y, state.F)
    wp.synchronize()
    x, h, m, rho = state.Y.numpy()[:, :3], state.smoothing_length.numpy(), state.mass.numpy(), state.density.numpy()
    assert h.max() / h.min() > 1.8
    rows = np.random.default_rng(0).choice(len(x), 600, replace=False)  # brute force for a quarter of them
    raw = x[rows, None, :] - x[None, :, :]
    d = raw - period * np.round(raw / period)
    w = cubic_w3(np.linalg.norm(d, axis=2), h[rows, None])
    assert np.allclose(rho[rows], (m[None, :] * w).sum(axis=1), rtol=1e-12, atol=0.0)
    for axis in (1, 2):
        assert np.any((w > 0) & (np.abs(raw[:, :, axis]) > 0.5 * period[axis]))
    F, v = state.F.numpy(), state.Y.numpy()[:, 3:6]
    a, dedt = F[:, 3:6], F[:, 6]
    assert np.all(np.abs((m[:, None] * a).sum(axis=0)) < 1e-13 * (m[:, None] * np.abs(a)).sum(axis=0))
    power = m * (v * a).sum(axis=1) + m * dedt
    assert abs(power.sum()) < 1e-13 * np.abs(power).sum()


def test_wrap_positions_per_axis():
    """Positions leave the box [-1, 1) x R x [0, 0.5) along x and z and come back by whole
    periods; the open y axis is left alone."""
    Y = wp.array(
        np.array([[1.3, 7.0, -0.1, 0, 0, 0, 1], [-1.2, -5.0, 0.7, 0, 0, 0, 1]], dtype=np.float64), dtype=wp.float64
    )
    wp.launch(hydro.wrap_positions, dim=2, inputs=[Y, wp.vec3d(-1.0, 0.0, 0.0), wp.vec3d(2.0, 0.0, 0.5)], device="cpu")
    out = Y.numpy()
    assert np.allclose(out[:, :3], [[-0.7, 7.0, 0.4], [0.8, -5.0, 0.2]], rtol=0, atol=1e-15)


def test_periods_must_be_whole_multiples_of_the_shortest():
    """The grid wraps all periodic axes with one cell size, so a period that is not a whole
    multiple of the shortest is refused (the library's ValueError; in a scene, exit 2 naming
    initial.cross_section)."""
    grid = NeighbourGrid(10, 3, "cpu", wp.float64)
    with pytest.raises(ValueError, match="whole multiples"):
        grid.fit(np.zeros((10, 3)), 0.05, period=(1.0, 0.3, 0.3))
    with pytest.raises(SceneError, match="initial.cross_section"):
        load_scene(SCENES / "sod_3d.yaml", {"initial.cross_section": 0.3})


@pytest.mark.parametrize(
    "overrides, where",
    [
        ({"verification.exact": "sedov"}, "verification.exact"),
        ({"hydro.smoothing.mode": "constant", "hydro.smoothing.length": 0.01}, "hydro.smoothing.mode"),
        ({"gravity": {"G": 1.0}}, "gravity"),
        ({"initial.particles": 2000}, "initial.particles"),
    ],
)
def test_bad_sod_box_scenes_name_the_key(overrides, where):
    """Wrong exact solution for the scene, constant h, gravity in a periodic box, or too few
    particles for the cross section (2h must stay below half of it): one SceneError naming the key."""
    with pytest.raises(SceneError, match=where.replace(".", r"\.")):
        scene = load_scene(SCENES / "sod_3d.yaml", {**QUIET, **overrides})
        warpsph.run(scene)


def test_scheme_box_of_a_sod_box_scene_is_the_initial_conditions_box():
    """The scheme reads the periodic box from the scene (periodic_box): for sod_box it is the
    box the particles were placed in (initial/sod_box.py), periodic along x, y and z."""
    scene = load_scene(SCENES / "sod_3d.yaml", QUIET)
    params = Params.from_scene(scene)
    layout = sod_box_layout(params.initial)
    scheme = HydroScheme.from_params(params, scene["initial"]["particles"], 3)
    assert scheme.periodic and scheme.period == layout["period"] and scheme.box_lo == layout["box_lo"]


@pytest.mark.parametrize("file", ["sedov.yaml", "evrard.yaml", "sod_3d.yaml"])
def test_preflight_memory_estimate_covers_the_3d_kinds(file):
    """The memory check counts the particles of each 3-D kind (initial.particles, 3-D bytes per
    particle): 10^12 of them are refused before anything is built, naming the key."""
    scene = load_scene(SCENES / file, {**QUIET, "initial.particles": 10**12})
    with pytest.raises(SceneError, match=r"initial\.particles: 1000000000000 particles need about"):
        preflight.check_scene(Params.from_scene(scene))


# --------------------------------------------------------------------------- the scenes


def test_sod_3d_star_states_at_small_n():
    """scenes/sod_3d.yaml at 5625 particles (cross section 0.2, 4 right / 8 left spacings
    across): the star-region plateaus (x-means over 0.03 < x < 0.15 and 0.22 < x < 0.3) hold
    p* = 0.30313 and u* = 0.92745 (Toro Table 4.2) to 5 % (measured: p 2.0 % / 0.6 % low, u
    2.5 % high / 2.7 % low), rho*_L = 0.42632 to 5 % (2.6 % low); L1(rho) over |x| < 0.4 is at
    most 0.0246 x 1.15 (measured 0.0246; 0.0128 at 19 440 and 0.0105 at 46 080 particles, see
    docs/verification-3d.md). On the bare lattice (jitter 0) p* comes out 29 % high instead."""
    scene = load_scene(SCENES / "sod_3d.yaml", {**QUIET, "initial.cross_section": 0.2, "initial.particles": 5625})
    result = warpsph.run(scene)
    f = result.final
    x = f["positions"][:, 0]
    left, right = (x > 0.03) & (x < 0.15), (x > 0.22) & (x < 0.3)
    for region in (left, right):
        assert f["pressure"][region].mean() == pytest.approx(0.30313, rel=0.05)
        assert f["velocities"][region, 0].mean() == pytest.approx(0.92745, rel=0.05)
    assert f["density"][left].mean() == pytest.approx(0.42632, rel=0.05)
    assert result.summary["l1_errors"]["density"] < 0.0246 * 1.15
    # the jitter stirs transverse motions, but the box's total transverse momentum stays 0
    m, v = f["masses"], f["velocities"]
    assert np.all(np.abs((m[:, None] * v[:, 1:]).sum(axis=0)) < 1e-12 * (m[:, None] * np.abs(v[:, 1:])).sum(axis=0))


def test_kinetic_energy_split_separates_mean_flow_scatter_and_rotation():
    """kinetic_energy_split on random points in a ball: a radial flow v_r = r has only mean-flow
    energy (1/2 sum m r^2 up to the bins' width: v_r varies by at most one bin width about each
    bin's mean); adding a rigid rotation about z puts exactly its energy 1/2 sum m (x^2 + y^2) into
    the tangential part; adding v_r noise of zero mean in every bin puts its energy into the
    radial scatter."""
    rng = np.random.default_rng(5)
    x = rng.uniform(-1.0, 1.0, (20000, 3))
    x = x[np.linalg.norm(x, axis=1) < 1.0]
    m = rng.uniform(0.5, 1.5, len(x))
    r = np.linalg.norm(x, axis=1)
    edges = np.linspace(0.0, 1.0, 101)
    radial = x.copy()  # v = r r_hat
    split = kinetic_energy_split(x, radial, m, edges)
    assert split["mean_radial_flow"] == pytest.approx(0.5 * np.sum(m * r * r), rel=1e-4)
    assert abs(split["radial_scatter"]) < 1e-4 * split["mean_radial_flow"]
    assert abs(split["tangential"]) < 1e-12 * split["mean_radial_flow"]
    rotation = np.stack([-x[:, 1], x[:, 0], np.zeros(len(x))], axis=1)
    split = kinetic_energy_split(x, radial + rotation, m, edges)
    assert split["tangential"] == pytest.approx(0.5 * np.sum(m * (x[:, 0] ** 2 + x[:, 1] ** 2)), rel=1e-12)
    # +-0.1 in v_r, paired within each bin so that every bin's mass-weighted mean is unchanged
    sign = np.zeros(len(x))
    bins = np.digitize(r, edges)
    for b in np.unique(bins):
        members = np.flatnonzero(bins == b)
        pairs = len(members) // 2 * 2
        sign[members[:pairs:2]], sign[members[1:pairs:2]] = 1.0 / m[members[:pairs:2]], -1.0 / m[members[1:pairs:2]]
    noise = 0.1 * sign / np.max(np.abs(sign))
    split_noisy = kinetic_energy_split(x, radial + noise[:, None] * x / r[:, None], m, edges)
    expected = 0.5 * np.sum(m * ((r + noise) ** 2 - r * r))
    assert split_noisy["radial_scatter"] - split["radial_scatter"] == pytest.approx(expected, rel=1e-9)


def test_sedov_shock_radius_at_8000_particles():
    """scenes/sedov.yaml on a 20^3 lattice: the shock radius (kinetic-energy-weighted radius,
    see verification_spherical.sedov_errors) within 5 % of R_s = 0.3475 at t = 0.05 (the issue's
    figure at ~1e4 particles; measured -2.2 % at 16^3, -0.1 % at 46^3, here -1.5 %), total
    energy conserved to 2e-3 (measured 5.7e-4 at 16^3, 6.7e-4 at 46^3: leapfrog with global
    steps), and the binned density peaks above 1.8 rho0 behind the shock (measured 1.79 at 16^3,
    1.97 here, 2.74 at 46^3; exact 4: the peak converges slowly, first order in h)."""
    scene = load_scene(SCENES / "sedov.yaml", {**QUIET, "initial.particles": 8000})
    result = warpsph.run(scene)
    sedov = result.summary["sedov"]
    assert result.summary["particles"] == 8000
    assert abs(sedov["shock_radius_relative_error"]) < 0.05
    assert abs(result.summary["relative_energy_change"]) < 2e-3
    assert sedov["peak_density"] > 1.8
    assert sedov["peak_radius"] < sedov["shock_radius"]
    # what a study reads from the summary
    assert spherical_metrics(result.summary)["shock_radius_error"] == abs(sedov["shock_radius_relative_error"])


def test_evrard_energy_conservation_at_5000_particles():
    """scenes/evrard.yaml at 5616 particles (tree gravity, theta 0.5) to t = 0.6, while a fifth
    of the potential energy turns into kinetic and thermal energy: the total is conserved to
    1e-3 of |E_pot(0)| (the issue's target at 1e5; measured 3e-4 at 2176 particles to t = 0.8),
    and the kinetic energy follows the 1-D reference's rise (both > 0.1 |E_pot(0)|, within 30 %:
    the SPH sphere's softened, lattice-sampled start is 2 % less bound than the continuum's)."""
    scene = load_scene(
        SCENES / "evrard.yaml",
        {
            **QUIET,
            "initial.particles": 5000,
            "time.t_end": 0.6,
            "time.output_interval": 0.2,
            "verification.shells": 200,
        },
    )
    result = warpsph.run(scene)
    collapse = result.summary["spherical_collapse"]
    assert result.summary["particles"] == 5616
    assert collapse["total_energy_drift"] < 1e-3
    last = collapse["energies"][-1]
    assert last["kinetic"] > 0.1 * collapse["energy_scale"]
    assert last["kinetic"] == pytest.approx(last["kinetic_reference"], rel=0.3)
    worst = max(
        abs(row[q] - row[f"{q}_reference"]) for row in collapse["energies"] for q in ("kinetic", "thermal", "potential")
    )
    assert spherical_metrics(result.summary)["collapse_energy_error"] == pytest.approx(
        worst / collapse["energy_scale"], rel=1e-15
    )
