"""The external point mass (warpsph/terms/point_mass.py, eqs. (17)-(18) of docs/physics.md).

Test particles are isolated (farther apart than the kernel support, constant h), so the hydro
pair loops add nothing and the orbit is the term's and the integrator's alone.
"""

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import warp as wp
from conftest import ROOT, SCENES

from warpsph import cli
from warpsph.config.params import Params
from warpsph.config.scene import load_scene
from warpsph.config.units import Units
from warpsph.integrate.choice import make_integrator
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState
from warpsph.run import Simulation

QUIET = {"output.vtk": False, "output.snapshots": False}
MASS = 1.0e-3  # of a test particle (no self-gravity: the scene has no gravity section)


def point_mass(gm, centre, softening, **overrides):
    return {
        "point_mass.mass": gm,
        "point_mass.G": 1.0,
        "point_mass.position": list(centre),
        "point_mass.softening": softening,
        **QUIET,
        **overrides,
    }


def isolated_model(positions, velocities, overrides, h=1.0e-3):
    """A force model of test particles under the scene's point mass: the Sedov scene's gas with a
    constant h (set in the typed parameters: the Sedov kind's own particles need adaptive h, test
    particles far apart would grow theirs without bound)."""
    params = Params.from_scene(load_scene(SCENES / "sedov.yaml", overrides))
    smoothing = replace(params.hydro.smoothing, mode="constant", length=h)
    params = replace(params, hydro=replace(params.hydro, smoothing=smoothing))
    n = len(positions)
    init = InitialParticles(
        np.asarray(positions, float),
        np.asarray(velocities, float),
        np.full(n, MASS),
        np.full(n, 1.0e-8),
        np.full(n, h),
        np.arange(n),
    )
    state = ParticleState(init, 3, "float64", "cpu")
    model = ForceModel(params, state)
    return model, state, make_integrator(model, params)


def circular_speed(gm, r, eps):
    """v^2 / r = |a| of (17) at radius r."""
    return np.sqrt(gm * r * r / (r * r + eps * eps) ** 1.5)


def orbit_errors(method, dt, gm, centre, r, eps, orbits=2.0):
    """Largest |r - r_0| and relative |E - E_0| over whole steps of a circular orbit, E = the
    kinetic energy + the term's energy()."""
    v = circular_speed(gm, r, eps)
    model, state, integ = isolated_model(
        [np.add(centre, [r, 0.0, 0.0])],
        [[0.0, v, 0.0]],
        point_mass(gm, centre, eps, **{"integrator.method": method, "integrator.dt": dt}),
    )
    integ.start()
    e0 = 0.5 * MASS * v * v + model.term_energy()
    assert e0 < 0.0
    dr = de = 0.0
    for _ in range(int(round(orbits * 2.0 * np.pi * r / v / dt))):
        integ.step(dt)
        y = state.Y.numpy()[0]
        dr = max(dr, abs(np.linalg.norm(y[:3] - centre) - r))
        de = max(de, abs(0.5 * MASS * np.dot(y[3:6], y[3:6]) + model.term_energy() - e0) / abs(e0))
    return dr, de


ORBITS = [(1.0, (0.5, -0.2, 0.1), 1.0, 0.05), (4.0, (0.0, 0.0, 0.0), 2.0, 0.0)]  # G M, r0, r, eps


@pytest.mark.parametrize("gm, centre, r, eps", ORBITS)
def test_a_circular_orbit_keeps_its_radius_and_energy_to_the_integrators_order(gm, centre, r, eps):
    """Halving dt divides a p-th order error by 2^p. Leapfrog (p = 2): the radius error by 4
    (3.5 .. 4.5 at 63 and 126 steps an orbit, where the dt^4 terms are below 1/8 of it). Its
    energy error is smaller still on a circular orbit: the modified energy leapfrog conserves
    differs from E by a dt^2 term that is constant along a circle, so E is kept to dt^4 (at
    least the factor 4 of second order is asserted; about 16 is measured). RK4 (p = 4): 16, to
    within its not yet asymptotic dt^5 terms (at least 12)."""
    period = 2.0 * np.pi * r / circular_speed(gm, r, eps)
    dt = period / 63.0
    coarse, fine = (orbit_errors("leapfrog", d, gm, np.array(centre), r, eps) for d in (dt, dt / 2))
    assert coarse[0] < 1e-2 * r and coarse[1] < 1e-3
    assert 3.5 < coarse[0] / fine[0] < 4.5, (coarse, fine)
    assert coarse[1] / fine[1] > 3.5, (coarse, fine)
    coarse, fine = (orbit_errors("rk4", d, gm, np.array(centre), r, eps) for d in (dt, dt / 2))
    assert coarse[0] < 1e-3 * r
    assert coarse[0] / fine[0] > 12.0 and coarse[1] / fine[1] > 12.0, (coarse, fine)


@pytest.mark.parametrize("gm, centre, eps", [(1.0, (0.3, -0.1, 0.2), 0.05), (2.5, (-1.0, 2.0, 0.0), 0.0)])
def test_the_acceleration_is_the_analytic_one_and_minus_the_gradient_of_phi(gm, centre, eps):
    """a_i of (17) at radii inside, at and far beyond the softening, in every direction; and
    a = -grad phi of (18) by central differences of the potential the term reports."""
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(40, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    radii = np.geomspace(0.02, 30.0, 40)
    x = np.add(centre, radii[:, None] * directions)
    model, state, _ = isolated_model(x, np.zeros_like(x), point_mass(gm, centre, eps), h=1e-4)
    term = next(t for t in model.terms if t.name == "point_mass")

    def evaluate(points):
        state.points.assign(points)
        F = wp.zeros(state.F.shape, dtype=state.scalar, device=state.device)
        term.accumulate(F)
        return F.numpy(), term.potential.numpy().copy()

    F, phi = evaluate(x)
    d = x - centre
    s2 = np.sum(d * d, axis=1) + eps * eps
    assert np.allclose(F[:, 3:6], -gm * d / s2[:, None] ** 1.5, rtol=1e-13, atol=0)
    assert np.all(F[:, [0, 1, 2, 6]] == 0.0)
    assert np.allclose(phi, -gm / np.sqrt(s2), rtol=1e-13, atol=0)
    step = 1e-5 * radii
    for axis in range(3):
        shift = np.zeros_like(x)
        shift[:, axis] = step
        gradient = (evaluate(x + shift)[1] - evaluate(x - shift)[1]) / (2 * step)
        assert np.allclose(-gradient, F[:, 3 + axis], rtol=1e-6, atol=1e-9 * np.max(np.abs(F[:, 3 + axis])))
    # the energy is the mass-weighted sum of phi at the last evaluated positions
    evaluate(x)
    assert term.energy() == pytest.approx(MASS * np.sum(-gm / np.sqrt(s2)), rel=1e-13)


@pytest.mark.parametrize("length, time", [(1.0, 1.0), (7.0e7, 1.9e3), (0.5, 4.0)])
def test_the_section_is_converted_to_the_runs_internal_units(length, time):
    """Scene units -> internal (planet scenes: SI -> G = 1 units): G M T^2 / L^3, r0 / L, eps / L,
    so that the acceleration in internal units times L / T^2 is the scene's."""
    gm, centre, eps = 3.0e5, np.array([2.0e3, -1.0e3, 5.0e2]), 40.0
    params = Params.from_scene(load_scene(SCENES / "sedov.yaml", point_mass(gm, centre, eps)))
    x = centre + np.array([[3.0e3, 1.0e2, -2.0e2], [0.0, 0.0, 10.0]])
    init = InitialParticles(x / length, np.zeros((2, 3)), np.ones(2), np.ones(2), np.full(2, 1e-9), np.arange(2))
    state = ParticleState(init, 3, "float64", "cpu")
    model = ForceModel(params, state, units=Units(length=length, mass=11.0, time=time, system="SI"))
    term = next(t for t in model.terms if t.name == "point_mass")
    state.points.assign(x / length)
    F = wp.zeros(state.F.shape, dtype=state.scalar, device=state.device)
    term.accumulate(F)
    d = x - centre
    want = -gm * d / (np.sum(d * d, axis=1) + eps * eps)[:, None] ** 1.5
    assert np.allclose(F.numpy()[:, 3:6] * length / time**2, want, rtol=1e-12, atol=0)


def test_inactive_particles_keep_their_force_and_individual_steps_keep_two_orbits():
    """Individual time steps: the term adds to the active particles only (an inactive one keeps
    F of its last evaluation, which has the external acceleration in it). Two circular orbits
    whose force limits put them in different bins keep their radii through an outer orbit."""
    gm, centre, eps = 1.0, np.array([0.2, 0.1, -0.3]), 0.02
    radii = np.array([1.0, 4.0])
    v = circular_speed(gm, radii, eps)
    x = centre + np.array([[radii[0], 0.0, 0.0], [0.0, -radii[1], 0.0]])
    vel = np.array([[0.0, v[0], 0.0], [v[1], 0.0, 0.0]])
    model, state, integ = isolated_model(x, vel, point_mass(gm, centre, eps, **{"integrator.timesteps": "individual"}))
    integ.start()
    state.active.assign([1.0, 0.0])
    before = state.F.numpy().copy()  # (a CPU array's numpy() is a view)
    model.rhs(state.Y, state.F)
    assert np.array_equal(state.F.numpy()[1], before[1])  # the inactive row untouched
    state.active.fill_(1.0)
    model.rhs(state.Y, state.F)
    t, period, dr, bins = 0.0, 2.0 * np.pi * radii[1] / v[1], np.zeros(2), set()
    while t < period:
        dt, _ = integ.step(integ.dt_next)
        t += dt
        bins.add(tuple(integ.time_bin.numpy()))
        dr = np.maximum(dr, np.abs(np.linalg.norm(state.Y.numpy()[:, :3] - centre, axis=1) - radii))
    assert any(a != b for a, b in bins), bins  # the two particles took different steps
    assert np.all(dr < 2e-3 * radii), dr


def test_the_terms_energy_is_in_the_runs_total_energy():
    """diagnostics: the run's gravitational energy is self-gravity's plus the external one, in
    scene units (here the Sedov blast at 512 particles, no self-gravity: the external alone)."""
    gm, centre, eps = 3.0, (0.7, 0.0, -0.4), 0.1
    scene = load_scene(SCENES / "sedov.yaml", {"initial.particles": 512, **point_mass(gm, centre, eps)})
    sim = Simulation(scene, "cpu")
    sim.integrator.start()
    particles = sim.host_particles()
    got = sim.diagnostics_now(particles)
    d = particles["positions"] - centre
    want = np.sum(particles["masses"] * -gm / np.sqrt(np.sum(d * d, axis=1) + eps * eps))
    assert got["gravitational_energy"] == pytest.approx(want, rel=1e-12)
    assert got["total_energy"] == pytest.approx(got["kinetic_energy"] + got["thermal_energy"] + want, rel=1e-12)


def test_the_point_mass_module_is_imported_only_with_its_section():
    code = (
        "import sys\n"
        "from warpsph.config.params import Params\nfrom warpsph.config.scene import load_scene\n"
        "from warpsph.config.scheme import HydroScheme\nfrom warpsph.terms import wanted_terms\n"
        "p = Params.from_scene(load_scene('scenes/sedov.yaml'))\n"
        "assert wanted_terms(p, HydroScheme.from_params(p, 100, 3))[-1].__name__ != 'PointMass'\n"
        "assert 'warpsph.terms.point_mass' not in sys.modules\n"
        "p = Params.from_scene(load_scene('scenes/sedov.yaml', {'point_mass.mass': 1.0}))\n"
        "assert wanted_terms(p, HydroScheme.from_params(p, 100, 3))[-1].__name__ == 'PointMass'\n"
        "assert 'warpsph.terms.point_mass' in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.mark.parametrize(
    "scene, sets, named",
    [
        ("sedov.yaml", ["point_mass.mass=-1"], "point_mass.mass"),
        ("sedov.yaml", ["point_mass.mass=0"], "point_mass.mass"),
        ("sedov.yaml", ["point_mass.mass=.inf"], "point_mass.mass"),
        ("sedov.yaml", ["point_mass.softening=0.1"], "point_mass.mass"),  # mass is required
        ("sedov.yaml", ["point_mass.mass=1", "point_mass.softening=-0.1"], "point_mass.softening"),
        ("sedov.yaml", ["point_mass.mass=1", "point_mass.G=0"], "point_mass.G"),
        ("sedov.yaml", ["point_mass.mass=1", "point_mass.position=[1, 2]"], "point_mass.position"),
        ("sedov.yaml", ["point_mass.mass=1", "point_mass.position=[1, x, 2]"], "point_mass.position[1]"),
        ("sedov.yaml", ["point_mass.mass=1", "point_mass.position=[1, .nan, 2]"], "point_mass.position[1]"),
        ("sedov.yaml", ["point_mass.mass=1", "point_mass.position=3"], "point_mass.position"),
        ("sedov.yaml", ["point_mass.mass=1", "point_mass.radius=3"], "point_mass.radius"),
        ("sod.yaml", ["point_mass.mass=1"], "point_mass"),
        (
            "sedov.yaml",
            ["point_mass.mass=1", "integrator.timesteps=individual", "integrator.hydro_kicks=pairwise"],
            "integrator.hydro_kicks",
        ),
        ("sod_3d.yaml", ["point_mass.mass=1"], "point_mass"),
    ],
)
def test_bad_values_are_refused_with_one_line(scene, sets, named, capsys, tmp_path):
    out = tmp_path / "out"
    argv = [str(SCENES / scene)] + [a for s in sets for a in ("--set", s)]
    code = cli.main([*argv, "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err and f"{named}:" in err, err
    assert not out.exists()
