"""Beyond the report's scheme: each accuracy option on its own, and scenes/sod_best.yaml.

Every option is off by default (scenes/sod.yaml is the report's scheme, unchanged). Each test
below switches one on and checks what it is for, with a threshold taken from the figure measured
at this commit (stated at each test, with its margin):

- initial.boundary: periodic     no end rarefactions (tube ends keep their initial density), exact
                                 conservation across the box boundary, lower L1 on the lab tube
- hydro.smoothing.mode: adaptive h = eta m / rho in 1-D with the grad-h terms, lower L1
- hydro.viscosity.switch         alpha decays to alpha_min away from the shock, lower L1
- hydro.viscosity.balsara        the Balsara factor: ~0 in shear, ~1 in compression (3-D)
- hydro.viscosity.form           the signal-velocity viscosity equals its formula
- hydro.conductivity             removes the pressure blip at the contact; energy conserved
- hydro.kernel                   (normalisation etc. in test_kernels.py) hash-grid sums equal
                                 brute force with the 3h / 2h supports; lattice density bias
- scenes/sod_best.yaml           meets SWIFT's GADGET-2 SPH at 400 particles: L1(rho) <= 0.0037
"""

import numpy as np
import pytest
import warp as wp
from conftest import SCENES

import warpsph
from warpsph.config.params import Params
from warpsph.config.scene import load_scene
from warpsph.errors import Interrupted, SceneError
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState
from warpsph.run import Simulation
from warpsph.verify.riemann_errors import exact_solution

QUIET = {"output.vtk": False, "output.snapshots": False}


def run(name, **overrides):
    return warpsph.run(warpsph.load_scene(SCENES / name, overrides))


def l1(result):
    return result.summary["l1_errors"]["density"]


def evolve(scene):
    """Run a scene's integrator to t_end by hand; returns the Simulation (its model's arrays)."""
    sim = Simulation(scene)
    integ = sim.integrator
    integ.start()
    t, t_end = 0.0, sim.t_end
    while t < t_end * (1 - 1e-12):
        dt = min(integ.dt_next, t_end - t)
        dt_taken, _ = integ.step(dt)
        t += dt_taken
    wp.synchronize()
    return sim


@pytest.fixture(scope="module")
def report():
    """The report's scheme (scenes/sod.yaml)."""
    return run("sod.yaml")


@pytest.fixture(scope="module")
def best():
    return run("sod_best.yaml", **QUIET)


# --------------------------------------------------------------------------- the report's scheme


def test_report_scheme_digits_unchanged(report):
    """The options leave scenes/sod.yaml alone: its L1 errors keep the digits measured before
    they existed (0.012413416, 0.016854333, 0.015155837; relative 1e-7 allows for a different
    CPU's last bits, nothing more)."""
    errors = report.summary["l1_errors"]
    assert errors["density"] == pytest.approx(0.012413416224567791, rel=1e-7)
    assert errors["velocity"] == pytest.approx(0.016854333253129527, rel=1e-7)
    assert errors["pressure"] == pytest.approx(0.015155836584429094, rel=1e-7)


# --------------------------------------------------------------------------- periodic tube


def test_periodic_tube_has_no_end_rarefactions(report):
    """boundary: periodic (the tube and its mirror image): the particles that start within 0.05
    of the tube ends keep their density to 1e-10 (measured 2e-14; the nearest wave is 0.3 away at
    t = 0.2), where the free tube's ends have rarefied by 87 % and 50 %; L1 falls to 0.0067 from
    0.0124 (required: below 0.6 x the free tube's, measured 0.54)."""
    scene = warpsph.load_scene(SCENES / "sod.yaml", {"initial.boundary": "periodic"})
    sim = Simulation(scene)
    sim.integrator.start()
    wp.synchronize()
    x0, rho0 = sim.state.Y.numpy()[:, 0].copy(), sim.state.density.numpy().copy()
    assert sim.state.count == 800 and sim.model.scheme.period == pytest.approx((2.4, 0.0, 0.0))
    result = warpsph.run(scene)
    rho = result.final["density"]
    for lo, hi in ((-0.6, -0.55), (0.55, 0.6)):
        sel = (x0 >= lo) & (x0 <= hi)
        assert sel.sum() >= 6
        assert np.max(np.abs(rho[sel] / rho0[sel] - 1.0)) < 1e-10
    x_free, rho_free = report.final["positions"][:, 0], report.final["density"]
    assert np.min(rho_free[x_free < -0.55]) < 0.5  # the free tube's left end has rarefied
    assert l1(result) < 0.6 * l1(report), (l1(result), l1(report))


def test_periodic_layout_is_the_tube_and_its_mirror():
    """2N particles, cell-centred on each side, mirror-symmetric about x_hi, all inside the box."""
    scene = warpsph.load_scene(SCENES / "sod.yaml", {"initial.boundary": "periodic"})
    from warpsph.initial import build_initial

    p = build_initial(Params.from_scene(scene)).particles
    x = p.positions[:, 0]
    assert p.count == 800 and np.all(p.masses == p.masses[0])
    assert x.min() == pytest.approx(-0.6 + 0.0009375) and x.max() == pytest.approx(1.8 - 0.0009375)
    assert np.allclose(np.sort(2 * 0.6 - x), np.sort(x), atol=1e-12)
    assert np.all(np.diff(x) > 0)  # one ordered lattice: tube, then its mirror image


def periodic_model(n=160, seed=3, **overrides):
    """A ForceModel over a disordered periodic 1-D gas (both states, random velocities): a box
    where nothing is symmetric, so conservation can only come from the pair forms."""
    rng = np.random.default_rng(seed)
    scene = load_scene(SCENES / "sod_best.yaml", {**QUIET, **overrides})
    period = 2.4
    x = -0.6 + np.sort(rng.uniform(0.0, period, n))
    pos = np.zeros((n, 3))
    pos[:, 0] = x
    vel = np.zeros((n, 3))
    vel[:, 0] = rng.normal(0.0, 0.3, n)
    e = rng.uniform(1.0, 3.0, n)
    m = rng.uniform(0.5, 1.5, n) * period / n
    init = InitialParticles(pos, vel, m, e, np.full(n, 1.5 * period / n), np.arange(n))
    state = ParticleState(init, 1, "float64", "cpu")
    model = ForceModel(Params.from_scene(scene), state)
    if model.scheme.switch:
        model.fields.alpha.assign(rng.uniform(0.1, 1.0, n))
    return model, state


def test_periodic_sums_equal_brute_force_minimum_image():
    """The hash grid (dims x cell = the period) finds every neighbour across the box boundary:
    density equals the O(N^2) minimum-image sum to 1e-12 for each kernel (support 3h for the
    quintic, 2h otherwise), h from the adaptive iteration."""
    from warpsph.kernels.smoothing import KERNEL_IDS

    for kernel in KERNEL_IDS:
        model, state = periodic_model(**{"hydro.kernel": kernel})
        model.rhs(state.Y, state.F)
        wp.synchronize()
        x = state.Y.numpy()[:, 0]
        h, m, rho = state.smoothing_length.numpy(), state.mass.numpy(), state.density.numpy()
        raw = x[:, None] - x[None, :]
        dx = raw - 2.4 * np.round(raw / 2.4)
        w = brute_w(kernel, np.abs(dx), h[:, None])
        assert np.allclose(rho, (m[None, :] * w).sum(axis=1), rtol=1e-12, atol=0), kernel
        assert np.any((w > 0) & (np.abs(raw) > 1.2))  # some pairs interact across the boundary


def brute_w(kernel, r, h):
    """1-D W(r, h) in numpy (independent of the Warp functions)."""
    R = r / h
    if kernel == "cubic_spline":
        f = np.where(R < 1, 2 / 3 - R**2 + 0.5 * R**3, np.where(R < 2, (2 - R) ** 3 / 6, 0.0))
    elif kernel == "quintic_spline":
        f = (
            np.where(R < 3, (3 - R) ** 5, 0.0)
            - 6 * np.where(R < 2, (2 - R) ** 5, 0.0)
            + 15 * np.where(R < 1, (1 - R) ** 5, 0.0)
        ) / 120
    else:
        s = R / 2
        if kernel == "wendland_c2":
            f = np.where(s < 1, 5 / 8 * (1 - s) ** 3 * (1 + 3 * s), 0.0)
        else:
            f = np.where(s < 1, 3 / 4 * (1 - s) ** 5 * (1 + 5 * s + 8 * s * s), 0.0)
    return f / h


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"hydro.conductivity": {"alpha_u": 1.0}},
        {"hydro.conductivity": {"alpha_u": 1.0, "signal": "velocity"}, "hydro.viscosity.form": "signal_velocity"},
        {"hydro.smoothing.mode": "constant", "hydro.smoothing.length": 0.02, "hydro.viscosity.switch": "none"},
    ],
)
def test_periodic_forces_conserve_momentum_and_energy(options):
    """In the disordered periodic box, with a random per-particle alpha: sum m a = 0 and
    sum m (v . a + de/dt) = 0 to round-off (1e-13 of the sums of magnitudes), with and without
    the conductivity term; the pair terms are antisymmetric, across the boundary too."""
    model, state = periodic_model(**options)
    model.rhs(state.Y, state.F)
    wp.synchronize()
    F, Y, m = state.F.numpy(), state.Y.numpy(), state.mass.numpy()
    a, v, dedt = F[:, 3], Y[:, 3], F[:, 6]
    assert abs(np.sum(m * a)) < 1e-13 * np.sum(m * np.abs(a))
    power = m * v * a + m * dedt
    assert abs(np.sum(power)) < 1e-13 * np.sum(np.abs(m * v * a) + np.abs(m * dedt))
    assert np.max(np.abs(dedt)) > 0.0


# --------------------------------------------------------------------------- adaptive h in 1-D


@pytest.mark.parametrize("eta", [1.2, 1.5, 2.0])
def test_adaptive_h_follows_eta_in_one_dimension(eta):
    """hydro.smoothing.mode: adaptive in 1-D (the report's scheme otherwise, in the periodic tube
    so that the states stay undisturbed): at t = 0.2, h = eta x the local spacing to 0.5 % in both
    undisturbed states (the cubic spline's lattice sum is up to 0.44 % off 1 at these eta, which
    is what separates rho h / m from eta), and rho h / m = eta to the Newton tolerance."""
    scene = warpsph.load_scene(
        SCENES / "sod.yaml",
        {"initial.boundary": "periodic", "hydro.smoothing.mode": "adaptive", "hydro.smoothing.eta": eta},
    )
    result = warpsph.run(scene)
    f = result.final
    x, h = f["positions"][:, 0], f["smoothing_length"]
    left, right = x < -0.3, (x > 0.4) & (x < 0.8)
    assert np.allclose(h[left] / 0.001875, eta, rtol=5e-3)
    assert np.allclose(h[right] / 0.0075, eta, rtol=5e-3)
    assert np.allclose(f["density"] * h / f["masses"], eta, rtol=2e-4)


def test_adaptive_h_improves_the_report_scheme(report):
    """Adaptive h alone (eta 1.0, grad-h terms; free ends, RK45, the report's viscosity): L1 falls
    from 0.0124 to 0.0104 (required: below 1.1 x the measured 0.01042, still below 0.0124)."""
    result = run("sod.yaml", **{"hydro.smoothing.mode": "adaptive", "hydro.smoothing.eta": 1.0})
    assert l1(result) < 1.1 * 0.01042 < l1(report), l1(result)


def test_fast_adaptive_h_matches_the_full_iteration():
    """hydro.smoothing.fast (no density pass after convergence, constants out of the sums) gives
    the same solution within the h tolerance: L1 equal to 2 % (measured 1.4e-5 relative),
    densities to 1e-4 (measured 4.2e-6)."""
    slow = run("sod_best.yaml", **QUIET, **{"hydro.smoothing.fast": False})
    fast = run("sod_best.yaml", **QUIET)
    assert l1(fast) == pytest.approx(l1(slow), rel=0.02)
    assert np.max(np.abs(fast.final["density"] - slow.final["density"])) < 1e-4


def test_reach_bound_changes_no_bit():
    """The per-particle neighbour reach (a smaller pair-loop query where h varies) sums the same
    terms in the same order: the run is bitwise identical without it."""
    scene = warpsph.load_scene(SCENES / "sod_best.yaml", {**QUIET, "time.t_end": 0.05, "time.output_interval": 0.05})
    with_reach = warpsph.run(scene)
    try:
        ForceModel.REACH = False
        without = warpsph.run(scene)
    finally:
        ForceModel.REACH = True
    for key in ("positions", "velocities", "density", "internal_energy", "smoothing_length"):
        assert np.array_equal(with_reach.final[key], without.final[key]), key


# --------------------------------------------------------------------------- viscosity switches


@pytest.mark.parametrize("switch", ["morris_monaghan", "cullen_dehnen"])
def test_switch_lowers_alpha_away_from_the_shock(switch):
    """sod_best starts every alpha at alpha_max = 1. At t = 0.2, where nothing moves, alpha has
    decayed exactly as exp(-t/tau) towards alpha_min = 0.1 (tau = h/(0.1 c) for Morris &
    Monaghan, 2h/(0.1 c) for Cullen & Dehnen, whose h is the support radius): to 1e-3 in the
    undisturbed right state (measured 0.162 and 0.336 there) and on the left (tau 4x shorter:
    alpha_min to 2e-3); at the shock it is above 0.3 (measured 0.45 and 0.37); never outside
    [alpha_min, alpha_max]."""
    scene = warpsph.load_scene(SCENES / "sod_best.yaml", {**QUIET, "hydro.viscosity.switch": switch})
    sim = evolve(scene)
    x = sim.state.Y.numpy()[:, 0]
    alpha = sim.model.fields.alpha.numpy()
    h = sim.state.smoothing_length.numpy()
    c = sim.state.sound_speed.numpy()
    assert np.all(alpha >= 0.1 - 1e-12) and np.all(alpha <= 1.0 + 1e-12)
    tau = (1.0 if switch == "morris_monaghan" else 2.0) * h / (0.1 * c)
    right = (x > 0.4) & (x < 0.8)
    assert right.sum() > 40
    assert np.allclose(alpha[right], 0.1 + 0.9 * np.exp(-0.2 / tau[right]), rtol=0, atol=1e-3)
    left = x < -0.3
    assert np.all(np.abs(alpha[left] - 0.1) < 2e-3)
    x_shock = exact_solution(Params.from_scene(scene)).wave_speeds()["right_shock"] * 0.2
    near = np.abs(x - x_shock) < 0.02
    assert alpha[near].max() > 0.3, alpha[near].max()


def test_switch_improves_the_best_scene(best):
    """sod_best without its Morris & Monaghan switch (constant alpha = 1): L1 0.00363; with it
    0.00343 (required: at least 3 % lower, measured 5.5 %)."""
    without = run("sod_best.yaml", **QUIET, **{"hydro.viscosity.switch": "none"})
    assert l1(best) < 0.97 * l1(without), (l1(best), l1(without))


def test_switch_state_survives_resume(tmp_path):
    """The switch's alpha and last div v are checkpointed: an interrupted and resumed sod_best run
    ends bitwise identical to the uninterrupted one."""
    overrides = {**QUIET, "time.t_end": 0.04, "time.output_interval": 0.01, "checkpoints.interval": 0.005}
    scene = warpsph.load_scene(SCENES / "sod_best.yaml", overrides)
    full = warpsph.run(scene, out_dir=tmp_path / "full")
    count = {"n": 0}

    def stop():
        count["n"] += 1
        return "SIGINT" if count["n"] == 23 else None

    with pytest.raises(Interrupted):
        warpsph.run(scene, out_dir=tmp_path / "cut", should_stop=stop)
    resumed = warpsph.resume(tmp_path / "cut")
    for key in ("positions", "velocities", "density", "internal_energy", "smoothing_length"):
        assert np.array_equal(full.final[key], resumed.final[key]), key


def lattice_3d(velocity, n=8, h=1.3):
    """A cubic lattice (spacing 1) with a velocity field v(x); a ForceModel with Balsara and the
    Cullen & Dehnen switch on (3-D), evaluated once."""
    g = np.arange(n, dtype=float)
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    vel = velocity(pos)
    count = len(pos)
    init = InitialParticles(pos, vel, np.ones(count), np.full(count, 1.0), np.full(count, h), np.arange(count))
    scene = load_scene(
        SCENES / "sod.yaml",
        {
            "hydro.viscosity.balsara": True,
            "hydro.viscosity.switch": "cullen_dehnen",
            "hydro.viscosity.sound_speed": "adiabatic",
        },
    )
    state = ParticleState(init, 3, "float64", "cpu")
    model = ForceModel(Params.from_scene(scene), state)
    model.fields.div_v_old.fill_(-1.0)  # R_i = -1 (converging neighbours): the limiter's 2(1-R)^4 = 32
    model.rhs(state.Y, state.F)
    wp.synchronize()
    interior = np.all((pos >= 2.5) & (pos <= n - 3.5), axis=1)
    return model, interior


def test_balsara_factor_in_shear_and_compression():
    """Balsara (1995) in 3-D: pure shear v = (0.1 y, 0, 0) has curl and no divergence, f < 1e-3;
    pure compression v = -0.1 x has no curl, f > 0.99 (c/h = 0.9 is small against |div v| = 0.3).
    The Cullen & Dehnen limiter xi is likewise < 1e-3 in the shear and 1 in the compression. In
    1-D the factor is 1 (no curl)."""
    model, inner = lattice_3d(lambda p: np.stack([0.1 * p[:, 1], 0 * p[:, 0], 0 * p[:, 0]], axis=1))
    assert np.all(model.fields.balsara.numpy()[inner] < 1e-3)
    assert np.all(model.fields.gradient_limiter.numpy()[inner] < 1e-3)
    model, inner = lattice_3d(lambda p: -0.1 * p)
    assert np.all(model.fields.balsara.numpy()[inner] > 0.99)
    assert np.allclose(model.fields.gradient_limiter.numpy()[inner], 1.0)
    tube = Simulation(load_scene(SCENES / "sod_best.yaml", {"hydro.viscosity.balsara": True})).model
    assert not tube.scheme.velocity_gradients and np.all(tube.fields.balsara.numpy() == 1.0)


# --------------------------------------------------------------------------- viscosity forms


@pytest.mark.parametrize("form", ["monaghan", "signal_velocity"])
def test_viscosity_pair_term_equals_its_formula(form):
    """Two approaching particles (constant h): the viscous part of a_1 (the run minus the same
    run with alpha = beta = 0) equals -m Pi grad W with Pi from eqs. (10)-(12) or the
    signal-velocity form -alpha v_sig w / (2 rhobar), v_sig = c_1 + c_2 - beta w (to 1e-12)."""
    h, r, gamma = 0.1, 0.13, 1.4
    pos = np.array([[0.0, 0, 0], [r, 0, 0]])
    vel = np.array([[0.4, 0, 0], [-0.3, 0, 0]])
    e = np.array([2.0, 1.5])
    m = np.array([0.01, 0.01])
    acc = {}
    for a, b in ((1.3, 2.1), (0.0, 0.0)):
        init = InitialParticles(pos, vel, m, e, np.full(2, h), np.arange(2))
        scene = load_scene(
            SCENES / "sod.yaml",
            {
                "hydro.viscosity.form": form,
                "hydro.viscosity.alpha": a,
                "hydro.viscosity.beta": b,
                "hydro.viscosity.sound_speed": "adiabatic",
            },
        )
        state = ParticleState(init, 1, "float64", "cpu")
        model = ForceModel(Params.from_scene(scene), state)
        model.rhs(state.Y, state.F)
        wp.synchronize()
        acc[a] = state.F.numpy()[0, 3]
        rho = state.density.numpy()
    c = np.sqrt(gamma * (gamma - 1) * e)
    dx, dv = -r, 0.7
    R = r / h
    dWdr = -0.5 * (2 - R) ** 2 / h**2  # 1 <= R < 2
    grad = dWdr * dx / r
    rhobar = rho.mean()
    if form == "monaghan":
        phi = h * dv * dx / (r * r + (0.1 * h) ** 2)
        Pi = (-1.3 * c.mean() * phi + 2.1 * phi * phi) / rhobar
    else:
        w = dv * dx / r
        Pi = -0.5 * 1.3 * (c[0] + c[1] - 2.1 * w) * w / rhobar
    assert acc[1.3] - acc[0.0] == pytest.approx(-m[1] * Pi * grad, rel=1e-12)


# --------------------------------------------------------------------------- conductivity


def contact_blip(result, scene):
    """max |p - p*| / p* over the particles within 0.03 of the contact at t_end."""
    sol = exact_solution(Params.from_scene(scene))
    x = result.final["positions"][:, 0]
    near = np.abs(x - sol.u_star * result.summary["t_end"]) < 0.03
    return np.max(np.abs(result.final["pressure"][near] - sol.p_star)) / sol.p_star


def test_conductivity_removes_the_pressure_blip(best):
    """Price (2008) conductivity, alpha_u = 1, v_sig^u from the pressure jump, on sod_best: the
    pressure blip at the contact falls from 4.8 % of p* to 0.77 % (required: below 1.5 % and
    below a third of the blip without it), L1(p) falls too (0.00406 -> 0.00370), total energy
    changes no more than without it (the integrator's error: 4.8e-6 with, 7.1e-6 without)."""
    scene = warpsph.load_scene(SCENES / "sod_best.yaml", QUIET)
    with_cond = warpsph.run(scene.with_overrides({"hydro.conductivity": {"alpha_u": 1.0}}))
    blip_without, blip_with = contact_blip(best, scene), contact_blip(with_cond, scene)
    assert blip_with < 0.015 and blip_with < blip_without / 3, (blip_with, blip_without)
    assert with_cond.summary["l1_errors"]["pressure"] < best.summary["l1_errors"]["pressure"]
    assert abs(with_cond.summary["relative_energy_change"]) < 2e-5


# --------------------------------------------------------------------------- kernels


def lattice_density_error(kernel, eta=1.2, n=200):
    """|rho / rho_0 - 1| of a uniform periodic 1-D lattice with adaptive h = eta spacing."""
    init = InitialParticles(
        np.c_[np.arange(n) + 0.5, np.zeros(n), np.zeros(n)],
        np.zeros((n, 3)),
        np.ones(n),
        np.ones(n),
        np.full(n, eta),
        np.arange(n),
    )
    scene = load_scene(
        SCENES / "sod_best.yaml",
        {
            "hydro.kernel": kernel,
            "hydro.smoothing.eta": eta,
            "initial.x_range": [0.0, n / 2],
            "initial.interface": 50.0,
        },
    )
    state = ParticleState(init, 1, "float64", "cpu")
    model = ForceModel(Params.from_scene(scene), state)
    model.rhs(state.Y, state.F)
    wp.synchronize()
    return float(np.max(np.abs(state.density.numpy() - 1.0)))


def test_quintic_kernel_removes_the_lattice_density_bias():
    """A uniform lattice at eta = 1.2: the cubic spline's density is 1.76e-3 high, the quintic's
    3.8e-5 (required: below a tenth of the cubic's; Wendland C2 3.0e-3, C4 4.4e-3). With eta = 1.0 the cubic spline is
    exact (its lattice sum is a partition of unity), the reason sod_best uses eta 1.0."""
    cubic, quintic = lattice_density_error("cubic_spline"), lattice_density_error("quintic_spline")
    assert 1e-3 < cubic < 3e-3 and quintic < 0.1 * cubic, (cubic, quintic)
    assert lattice_density_error("cubic_spline", eta=1.0) < 1e-12


@pytest.mark.parametrize("kernel,eta,expected", [("quintic_spline", 0.8, 0.00375), ("wendland_c4", 1.1, 0.00564)])
def test_other_kernels_run_the_best_scene(kernel, eta, expected):
    """The other kernels on sod_best (their own eta): L1 within 10 % of the measured figure."""
    result = run("sod_best.yaml", **QUIET, **{"hydro.kernel": kernel, "hydro.smoothing.eta": eta})
    assert l1(result) == pytest.approx(expected, rel=0.1)


# --------------------------------------------------------------------------- the best scenes


def test_sod_best_meets_gadget2_at_400_particles(best):
    """scenes/sod_best.yaml, 400 particles per interface: L1(rho) <= 0.0037, SWIFT's GADGET-2 SPH
    on the same tube, window and exact solution (measured: 0.00343); the star plateaus within
    1 % of p* and u*."""
    assert l1(best) <= 0.0037, l1(best)
    scene = warpsph.load_scene(SCENES / "sod_best.yaml")
    sol = exact_solution(Params.from_scene(scene))
    x, f = best.final["positions"][:, 0], best.final
    star = (x > -0.04) & (x < 0.1)
    assert np.mean(f["pressure"][star]) == pytest.approx(sol.p_star, rel=0.01)
    assert np.mean(f["velocities"][star, 0]) == pytest.approx(sol.u_star, rel=0.01)


def test_sod_classic_best():
    """scenes/sod_classic_best.yaml (Sod 1978, 800 per interface): L1(rho) 0.00188, within 10 %
    (sod_classic.yaml, the report's scheme: 0.0128)."""
    assert l1(run("sod_classic_best.yaml", **QUIET)) == pytest.approx(0.00188, rel=0.1)


@pytest.mark.parametrize(
    "overrides,path",
    [
        ({"hydro.viscosity.switch": "morris_monaghan", "hydro.viscosity.alpha_min": 1.0}, "hydro.viscosity.alpha_min"),
        ({"initial.boundary": "periodic", "hydro.smoothing.length": 0.7}, "hydro.smoothing.length"),
        ({"hydro.kernel": "bessel"}, "hydro.kernel"),
        ({"hydro.conductivity": {"alpha_u": -1.0}}, "hydro.conductivity.alpha_u"),
    ],
)
def test_bad_option_values_name_the_key(overrides, path):
    with pytest.raises(SceneError) as info:
        warpsph.load_scene(SCENES / "sod.yaml", overrides)
    assert path in str(info.value) and "\n" not in str(info.value)


def test_non_cubic_kernel_refused_with_gravity():
    with pytest.raises(SceneError) as info:
        warpsph.load_scene(SCENES / "planet.yaml", {"hydro.kernel": "wendland_c4"})
    assert "hydro.kernel" in str(info.value)


HAS_CUDA = any(d.is_cuda for d in wp.get_devices())


@pytest.mark.skipif(not HAS_CUDA, reason="needs a CUDA device (Warp sees none on this machine)")
@pytest.mark.parametrize(
    "extra",
    [
        {},
        {
            "hydro.conductivity": {"alpha_u": 1.0},
            "hydro.viscosity.switch": "cullen_dehnen",
            "hydro.kernel": "quintic_spline",
            "hydro.smoothing.eta": 0.8,
        },
    ],
)
def test_best_scene_cuda_matches_cpu(extra):
    """The options run unchanged on CUDA (periodic grid, reach bound with float atomics, switch,
    conductivity, kernels): the same steps, L1 equal to 1e-6 relative (summation order within a
    hash-grid cell may differ: round-off only)."""
    scene = warpsph.load_scene(SCENES / "sod_best.yaml", {**QUIET, **extra})
    cpu = warpsph.run(scene, device="cpu")
    gpu = warpsph.run(scene, device="cuda:0")
    assert cpu.summary["steps"] == gpu.summary["steps"]
    for q in ("density", "velocity", "pressure"):
        assert gpu.summary["l1_errors"][q] == pytest.approx(cpu.summary["l1_errors"][q], rel=1e-6)
