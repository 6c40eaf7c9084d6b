"""Numerical stability at the extremes: every case either completes with an error bounded as
stated here, or stops with a clear message. Never a silent NaN, never a hang.

Thresholds are of two kinds, each stated where it is used:
- pinned: the figure measured at this commit (CPU, bitwise reproducible) times a stated margin;
  like tests/test_sod.py, the margin absorbs a change of summation order, not of the scheme;
- derived: from resolution, round-off or a reference computed in the test (the L1 error of the
  unevolved initial data, a brute-force sum, the exact solution's star states).

Budget: about a minute on two cores (the 1e6-particle case takes two steps).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
import warp as wp
from conftest import SCENES

import warpsph
from warpsph.config.params import Params
from warpsph.config.scene import load_scene
from warpsph.errors import NumericalError, SceneError
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState
from warpsph.run import UnstableTimeStepWarning
from warpsph.studies.report import diagnostic_metrics
from warpsph.verify.exact.riemann import l1_errors
from warpsph.verify.riemann_errors import exact_solution

SOD = SCENES / "sod.yaml"
QUANTITIES = ("density", "velocity", "pressure", "internal_energy")
COURANT_LIMIT_LAB = 0.00115  # the lab tube's Courant limit at t = 0 (h = 0.01, C = 0.3), run.py's message


def initial_data_l1(scene, t):
    """L1 error of the unevolved initial data against the exact solution at t: what a scheme that
    did nothing would score (the scale that makes an L1 figure meaningful)."""
    init, gamma = scene["initial"], scene["gas"]["gamma"]
    from warpsph.initial.tube import riemann_tube

    x = riemann_tube(Params.from_scene(scene).initial, gamma, 1.0).positions[:, 0]
    left = x < init["interface"]
    side = {q: np.where(left, init["left"][q], init["right"][q]) for q in ("density", "velocity", "pressure")}
    e = side["pressure"] / ((gamma - 1.0) * side["density"])
    return l1_errors(
        x,
        side["density"],
        side["velocity"],
        side["pressure"],
        e,
        exact_solution(Params.from_scene(scene)),
        t,
        window=scene["verification"]["window"],
    )


def assert_all_finite(final):
    for name in ("positions", "velocities", "internal_energy", "density", "pressure", "smoothing_length"):
        assert np.all(np.isfinite(final[name])), name
    assert np.all(final["internal_energy"] > 0) and np.all(final["density"] > 0)


# =========================================================================== Riemann problems

# Measured L1 errors (particle mean over Toro's [0, 1] = the window [-0.5, 0.5]) of the shipped
# scenes at this commit; pinned with a 15 % margin. Adaptive h, Monaghan alpha = 1, beta = 2,
# leapfrog at Courant 0.3, free tube ends outside the reach of their rarefactions.
TORO_L1 = {
    "toro_1": {"density": 0.006172, "velocity": 0.012215, "pressure": 0.007806, "internal_energy": 0.016684},
    "toro_2": {"density": 0.009846, "velocity": 0.009051, "pressure": 0.005073, "internal_energy": 0.005254},
    "toro_3": {"density": 0.074958, "velocity": 0.265905, "pressure": 13.709041, "internal_energy": 9.815104},
    "toro_4": {"density": 0.07393, "velocity": 0.081452, "pressure": 1.462506, "internal_energy": 1.022674},
    "toro_5": {"density": 0.207481, "velocity": 0.062286, "pressure": 16.620362, "internal_energy": 1.673513},
}
# ... and, resolution-independent, each L1 must be below this fraction of the unevolved initial
# data's L1: the run has captured most of the evolution. The worst measured ratio is 0.17
# (toro_4's density: the shock-compressed shell, rho 5.99 over 0.04, is smeared over ~4 h).
MAX_FRACTION_OF_INITIAL_L1 = 0.25


@pytest.mark.parametrize("name", sorted(TORO_L1))
def test_toro_tests_complete_with_bounded_l1(name):
    scene = load_scene(SCENES / f"{name}.yaml")
    result = warpsph.run(scene)
    assert result.summary["status"] == "completed"
    assert result.summary["t_end"] == pytest.approx(scene["time"]["t_end"])
    assert_all_finite(result.final)
    errors = result.summary["l1_errors"]
    baseline = initial_data_l1(scene, result.summary["t_end"])
    for q in QUANTITIES:
        assert errors[q] <= 1.15 * TORO_L1[name][q], (q, errors[q])
        assert errors[q] <= MAX_FRACTION_OF_INITIAL_L1 * baseline[q], (q, errors[q], baseline[q])
    # no boundary or reflection: total energy is conserved to the time integration error
    assert abs(result.summary["relative_energy_change"]) < 1e-4  # measured <= 5.3e-6


def test_123_problem_forms_the_near_vacuum_with_positive_energy():
    """Toro's test 2: between the rarefactions the exact density falls to 0.0219 and p* to
    0.00189. The run must keep e > 0 everywhere (leapfrog's energy update could overshoot below
    zero; the run would then stop with exit 3: it does not) and form the near vacuum: equal-mass
    particles there are m / rho = 0.11 apart, and the two innermost ones (measured at -+0.059)
    have density below 0.05 (measured 0.036, exact at their places 0.024; initially 1) and
    pressure below 0.01 (initially 0.4). Adaptive h lets them keep neighbours (h = 0.084)."""
    scene = load_scene(SCENES / "toro_2.yaml")
    f = warpsph.run(scene).final
    x = f["positions"][:, 0]
    inner = np.argsort(np.abs(x))[:2]
    assert np.all(np.abs(x[inner]) < 0.1)
    assert np.all(f["density"][inner] < 0.05)
    assert np.all(f["pressure"][inner] < 0.01)
    assert f["internal_energy"].min() > 0


# Lab tube with gamma = 5/3 (scenes/sod_gamma53.yaml), measured; 10 % margin as in test_sod.py.
GAMMA53_L1 = {"density": 0.017462, "velocity": 0.024234, "pressure": 0.024784, "internal_energy": 0.022405}


def test_lab_tube_gamma_five_thirds_against_exact():
    """Same tube, another gamma: the exact solution moves (p* 0.4217, u* 0.6142 instead of 0.4293,
    0.6731); L1 pinned, and the star plateaus (4 h from every front) within 2 % of p* and u*,
    as test_sod.py asks for gamma = 1.4 (so a gamma left at 1.4 anywhere would fail)."""
    scene = load_scene(SCENES / "sod_gamma53.yaml")
    result = warpsph.run(scene)
    errors = result.summary["l1_errors"]
    for q, ref in GAMMA53_L1.items():
        assert abs(errors[q] - ref) <= 0.1 * ref, (q, errors[q])
    sol = exact_solution(Params.from_scene(scene))
    speeds, t, h = sol.wave_speeds(), result.summary["t_end"], 0.01
    x = result.final["positions"][:, 0]
    sel = (
        (x > speeds["left_tail"] * t + 4 * h)
        & (x < speeds["right_shock"] * t - 4 * h)
        & (np.abs(x - sol.u_star * t) > 4 * h)
    )
    assert sel.sum() >= 15
    assert np.mean(result.final["pressure"][sel]) == pytest.approx(sol.p_star, rel=0.02)
    assert np.mean(result.final["velocities"][sel, 0]) == pytest.approx(sol.u_star, rel=0.02)


# =========================================================================== time steps


def test_fixed_dt_above_the_courant_limit_warns_with_the_limit():
    """RK4 at dt = 0.005 is 4.3x the Courant limit (0.00115): below what RK4 survives (8x), so it
    runs, with a warning that names the limit; the result still matches the lab report (10 %)."""
    scene = load_scene(SOD, {"integrator.method": "rk4", "integrator.dt": 0.005})
    with pytest.warns(UnstableTimeStepWarning, match=r"exceeds the Courant limit 0\.00115 at t = 0 \(4\.3x\)"):
        result = warpsph.run(scene)
    assert result.summary["l1_errors"]["density"] == pytest.approx(0.0125, rel=0.1)


@pytest.mark.parametrize("method, dt, multiple", [("leapfrog", 0.005, "4.3x"), ("rk4", 0.012, "10.4x")])
def test_fixed_dt_beyond_survival_is_refused_before_writing(method, dt, multiple, tmp_path):
    out = tmp_path / "out"
    scene = load_scene(SOD, {"integrator.method": method, "integrator.dt": dt})
    with pytest.raises(
        SceneError, match=rf"integrator.dt: {dt:g} is {multiple} the Courant limit 0\.00115 .*allow_unstable_dt"
    ):
        warpsph.run(scene, out_dir=out)
    assert not out.exists()


@pytest.mark.parametrize(
    "method, dt, step, quantity",
    [("leapfrog", 0.006, 5, "velocity"), ("rk4", 0.02, 2, "position")],
)
def test_forced_blow_up_stops_at_the_first_non_finite_value(method, dt, step, quantity, tmp_path):
    """Forced (allow_unstable_dt) beyond the limit, the run blows up. It stops at the step that
    produced the first non-finite value, names the step, time, quantity and a particle, and keeps
    the last good snapshot, which is finite. Running to the step before completes with a finite
    state: the step named is the first bad one."""
    overrides = {
        "integrator.method": method,
        "integrator.dt": dt,
        "integrator.allow_unstable_dt": True,
        "time.output_interval": 2 * dt,
    }
    out = tmp_path / "out"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableTimeStepWarning)
        with pytest.raises(NumericalError) as info:
            warpsph.run(load_scene(SOD, overrides), out_dir=out)
        message = str(info.value)
        assert message.startswith(f"numerical failure at step {step}, t = {step * dt:g}: {quantity} is non-finite for ")
        assert "(first: particle_id " in message and "last good snapshot: " in message
        snapshot = message.split("last good snapshot: ")[1]
        with h5py.File(snapshot) as f:
            t_good = f["Header"].attrs["Time"]
            assert t_good == pytest.approx(2 * dt * ((step - 1) // 2))
            for name in ("Coordinates", "Velocities", "InternalEnergies", "Densities"):
                assert np.all(np.isfinite(f[f"PartType0/{name}"][...])), name
        before = load_scene(SOD, {**overrides, "time.t_end": (step - 1) * dt, "time.output_interval": (step - 1) * dt})
        good = warpsph.run(before)
    assert good.summary["steps"] == step - 1
    assert_all_finite(good.final)


# =========================================================================== resolution and smoothing

# Lab tube (rk45 as in sod.yaml; L1 0.01241 at h = 0.01), measured, 15 % margin.
SMOOTHING_L1 = {
    # 2h = 0.006 < the right spacing 0.0075: the right-hand particles have no neighbour at all
    # (rho = m W(0) = 0.417 instead of 0.25) until the shock reaches them; the left (spacing
    # 0.001875) keeps 3 per side. It runs; L1 is 3.4x the lab's.
    0.003: 0.041915,
    # h = 10x the right spacing (40x the left): ~80-320 neighbours, fronts smeared over ~4 h;
    # L1 is 4.7x the lab's (L1 ~ h at fronts would give 7.5x; the plateaus are unaffected).
    0.075: 0.058943,
}


@pytest.mark.parametrize("h", sorted(SMOOTHING_L1))
def test_very_few_and_very_many_neighbours(h):
    result = warpsph.run(load_scene(SOD, {"hydro.smoothing.length": h}))
    assert_all_finite(result.final)
    l1 = result.summary["l1_errors"]["density"]
    assert l1 <= 1.15 * SMOOTHING_L1[h], l1
    assert abs(result.summary["relative_energy_change"]) < 5e-3  # measured 1.3e-3 (h = 0.003), 1e-10 (h = 0.075)


# Lab tube at N particles with h = 0.01 * 400 / N (fixed neighbour number), leapfrog, t = 0.2;
# measured, 15 % margin. 10 particles (8 left, 2 right: the scene's minimum) have h = 0.4, a third
# of the tube: the run completes, but the free ends' smearing reaches across the window and L1
# (0.146) is worse than the unevolved data's (0.127). From 100 particles on the run beats them
# (0.035 against 0.18) and L1 falls roughly as N^-0.7.
PARTICLE_COUNT_L1 = {10: 0.145636, 100: 0.034637, 1000: 0.007899}


@pytest.mark.parametrize("n", sorted(PARTICLE_COUNT_L1))
def test_particle_counts_from_10_to_1000_full_run(n):
    scene = load_scene(
        SOD, {"initial.particles": n, "hydro.smoothing.length": 0.01 * 400 / n, "integrator.method": "leapfrog"}
    )
    result = warpsph.run(scene)
    assert_all_finite(result.final)
    l1 = result.summary["l1_errors"]["density"]
    assert l1 <= 1.15 * PARTICLE_COUNT_L1[n], l1
    if n >= 100:
        assert l1 < 0.25 * initial_data_l1(scene, 0.2)["density"]  # measured 0.19 (N = 100), 0.044 (1000)


@pytest.mark.parametrize("n", [10**5, 10**6])
def test_particle_counts_1e5_and_1e6_two_steps(n):
    """Two leapfrog steps at half the Courant limit (which scales with h = 4/N). Away from the
    interface and the free ends (10 h) the lattice is uniform: the density is the lattice sum
    m sum_k W(k dx, h) and the forces cancel, so nothing moves but round-off. Momentum is
    conserved to round-off. The energy change comes from the ~20 particles at the interface
    alone, so N |dE/E| is independent of N: measured 1.534e-5 at 1e5 and 1e6; bound 2e-5 / N."""
    h = 0.01 * 400 / n
    dt = 0.5 * COURANT_LIMIT_LAB * 400 / n
    scene = load_scene(
        SOD,
        {
            "initial.particles": n,
            "hydro.smoothing.length": h,
            "integrator.method": "leapfrog",
            "integrator.dt": dt,
            "time.t_end": 2 * dt,
            "time.output_interval": 2 * dt,
            "verification": None,
        },
    )
    result = warpsph.run(scene)
    f = result.final
    assert result.summary["steps"] == 2 and result.summary["particles"] == n
    assert_all_finite(f)
    x, v, m = f["positions"][:, 0], f["velocities"][:, 0], f["masses"]
    assert abs(np.sum(m * v)) <= 1e-12 * np.sum(m * np.abs(v)) + 1e-300
    assert abs(result.summary["relative_energy_change"]) < 2e-5 / n
    for side, (lo, hi), rho0, dx in (("left", (-0.6, 0.0), 1.0, m[0] / 1.0), ("right", (0.0, 0.6), 0.25, m[0] / 0.25)):
        inner = (x > lo + 10 * h) & (x < hi - 10 * h)
        k = np.arange(-int(2 * h / dx) - 1, int(2 * h / dx) + 2)
        R = np.abs(k * dx) / h
        w = np.where(R < 1, 2 / 3 - R**2 + 0.5 * R**3, np.where(R < 2, (2 - R) ** 3 / 6, 0.0)) / h
        lattice = m[0] * w.sum()
        assert np.allclose(f["density"][inner], lattice, rtol=1e-9), side
        # the M4 spline's lattice sum is rho to 0.4 % at h/dx = 4/3 (right; measured +0.39 %), to 1e-6 at 16/3 (left)
        assert lattice == pytest.approx(rho0, rel=5e-3)
        assert np.abs(v[inner]).max() < 1e-9, side


# =========================================================================== precision


@pytest.fixture(scope="module")
def planet_cache(tmp_path_factory):
    return str(tmp_path_factory.mktemp("relaxed"))


def planet_run(cache, **overrides):
    base = {"time.t_end": 2000.0, "time.output_interval": 500.0, "initial.relax.cache_dir": cache}
    return warpsph.run(load_scene(SCENES / "planet.yaml", {**base, **overrides}))


def test_float32_planet_in_si_units_against_float64(planet_cache):
    """The SI planet (1.75e27 kg, 7e7 m, G m ~ 1e17) in float32: the internal units (G = 1,
    R = 1, M = 1) keep every value O(1), so float32 neither overflows nor loses G m. Both
    precisions start from the same relaxed planet (relaxed once in float64, read as a snapshot
    body) and run 1.2 t_dyn (56 steps each). Measured (printed with -s): positions differ by
    5.0e-7 r90, densities by 1.9e-6; energy error 1.29e-6 of |E_grav| in both; angular momentum
    error 5.4e-9 (float32) against 8e-18 (float64) of M sqrt(G M r90). Bounds: float32's
    conservation errors within 2x float64's plus 1e-6 (its round-off scale: 6e-8 per operation,
    grown over ~60 steps of ~60-neighbour sums), the two final states within 10x the measured
    difference (1e-5 r90 in positions, 2e-5 in densities)."""
    planet_run(planet_cache, **{"time.t_end": 1.0, "time.output_interval": 1.0})  # relax (or reuse) in float64
    (relaxed,) = sorted(Path(planet_cache).glob("planet-*.hdf5"))
    body = {"initial.bodies": [{"source": "snapshot", "file": str(relaxed)}]}
    r64 = planet_run(planet_cache, **body)
    r32 = planet_run(planet_cache, **body, **{"scene.precision": "float32"})
    scene = load_scene(SCENES / "planet.yaml")
    m64, m32 = (
        diagnostic_metrics(r64.diagnostics, Params.from_scene(scene)),
        diagnostic_metrics(r32.diagnostics, Params.from_scene(scene)),
    )
    assert_all_finite(r32.final)
    r90 = r64.diagnostics[0]["r90_body0"]
    dx = np.abs(r32.final["positions"] - r64.final["positions"]).max() / r90
    drho = np.abs(r32.final["density"] / r64.final["density"] - 1).max()
    print(
        f"\nfloat32 - float64: positions {dx:.2e} r90, densities {drho:.2e}; "
        f"energy error {m32['energy_error']:.2e} vs {m64['energy_error']:.2e}; "
        f"L error {m32['angular_momentum_error']:.2e} vs {m64['angular_momentum_error']:.2e}; "
        f"steps {r32.summary['steps']} vs {r64.summary['steps']}"
    )
    assert m32["energy_error"] <= 2 * m64["energy_error"] + 1e-6
    assert m32["angular_momentum_error"] <= 2 * m64["angular_momentum_error"] + 1e-6
    assert dx < 1e-5 and drho < 2e-5


def test_float32_against_float64_on_the_lab_tube():
    """Same scene, both precisions: the L1 errors differ by ~1e-6 (1e-4 of L1), particle
    densities by at most 5.4e-5 (at the shock, where a position shift of float32 size moves a
    steep profile; RK45 also takes 46 steps instead of 44). Bounds 10x the measurement."""
    r64 = warpsph.run(load_scene(SOD))
    r32 = warpsph.run(load_scene(SOD, {"scene.precision": "float32"}))
    assert r32.summary["precision"] == "float32"
    e64, e32 = r64.summary["l1_errors"], r32.summary["l1_errors"]
    print("\nfloat32 - float64 L1: " + ", ".join(f"{q} {e32[q] - e64[q]:+.2e}" for q in QUANTITIES))
    for q in QUANTITIES:
        assert abs(e32[q] - e64[q]) <= 1e-3 * e64[q], q
    assert np.abs(r32.final["density"] - r64.final["density"]).max() < 5.4e-4


# =========================================================================== geometry


def _model(scene, x, v, m, e, h, dim):
    n = len(m)
    init = InitialParticles(
        positions=x, velocities=v, masses=m, internal_energy=e, smoothing_length=np.full(n, h), particle_id=np.arange(n)
    )
    state = ParticleState(init, dim, "float64", "cpu")
    model = ForceModel(Params.from_scene(scene), state, internal={"G": 1.0})
    model.rhs(state.Y, state.F)
    wp.synchronize()
    grav = model.gravity.potential.numpy().copy() if model.gravity is not None else None
    return state.F.numpy().copy(), state.density.numpy().copy(), grav


@pytest.mark.parametrize("dim", [1, 3])
def test_coincident_particles_split_changes_nothing(dim):
    """r = 0 in the kernels and in gravity: split particle 0 into two coincident halves. Both
    halves must move exactly like the whole (their own pair has grad W = 0, no viscosity, no
    gravity at r = 0), and every other particle must feel the same forces, since each sum is
    linear in m_j and the halves' density equals the whole's. 3-D includes softened self-gravity
    (constant h, G = 1). Round-off only: rtol 1e-12."""
    rng = np.random.default_rng(1)
    n = 40 if dim == 1 else 120
    x = np.zeros((n, 3))
    x[:, :dim] = rng.uniform(-0.1, 0.1, (n, dim))
    x[1] = x[0] + np.array([0.003, 0.0, 0.0])  # a close neighbour of the split particle too
    v = np.zeros((n, 3))
    v[:, :dim] = rng.normal(0, 0.3, (n, dim))
    m, e = np.full(n, 0.01), rng.uniform(1.0, 2.0, n)
    h = 0.02 if dim == 1 else 0.05
    if dim == 1:
        scene = load_scene(SOD)
    else:
        scene = load_scene(
            SCENES / "planet.yaml", {"hydro.smoothing.mode": "constant", "hydro.smoothing.length": h, "gravity.G": 1.0}
        )
    F, rho, _ = _model(scene, x, v, m, e, h, dim)
    xs, vs, es = np.vstack([x[:1], x]), np.vstack([v[:1], v]), np.concatenate([e[:1], e])
    ms = np.concatenate([[m[0] / 2, m[0] / 2], m[1:]])
    Fs, rhos, _ = _model(scene, xs, vs, ms, es, h, dim)
    assert np.all(np.isfinite(Fs)) and np.all(np.isfinite(rhos))
    scale = np.abs(F).max(axis=0) + 1e-300
    for half in (0, 1):
        assert np.all(np.abs(Fs[half] - F[0]) <= 1e-12 * scale), half
        assert rhos[half] == pytest.approx(rho[0], rel=1e-12)
    assert np.all(np.abs(Fs[2:] - F[1:]) <= 1e-12 * scale)
    assert np.allclose(rhos[2:], rho[1:], rtol=1e-12)


def test_particles_far_outside_the_initial_box():
    """Toro-2-like expansion (u = -2 / +2) to t = 1 with a single output, so the hash grid is
    fitted to the initial tube [-0.6, 0.6] only and never refitted: the gas ends up over
    [-3.65, 3.65], six times the fitted box (Warp wraps cells modulo the grid dims). The final
    density, which the run computed through the grid, equals the O(N^2) brute-force sum over the
    final positions to round-off (so no neighbour was missed); momentum stays zero to round-off."""
    h = 0.005
    overrides = {
        "initial.particles": 480,
        "initial.left": {"density": 1.0, "velocity": -2.0, "pressure": 0.4},
        "initial.right": {"density": 1.0, "velocity": 2.0, "pressure": 0.4},
        "hydro.smoothing.length": h,
        "hydro.viscosity.beta": 2.0,
        "integrator.method": "leapfrog",
        "time.t_end": 1.0,
        "time.output_interval": 1.0,
        "verification": None,
    }
    result = warpsph.run(load_scene(SOD, overrides))
    f = result.final
    x, m = f["positions"][:, 0], f["masses"]
    assert x.max() - x.min() > 5 * 1.2
    R = np.abs(x[:, None] - x[None, :]) / h
    w = np.where(R < 1, 2 / 3 - R**2 + 0.5 * R**3, np.where(R < 2, (2 - R) ** 3 / 6, 0.0)) / h
    assert np.allclose(f["density"], (m[None, :] * w).sum(axis=1), rtol=1e-12, atol=0)
    assert abs(np.sum(m * f["velocities"][:, 0])) < 1e-12 * np.sum(m * np.abs(f["velocities"][:, 0]))
    assert_all_finite(f)


def test_planet_losing_mass_to_escaping_particles(planet_cache):
    """The relaxed planet spun up to 1e-3 rad/s (breakup is sqrt(G M / r^3) = 7.5e-4 rad/s at the
    outermost particles, 5.9e7 m) sheds its equator. After 6000 s (3.5 t_dyn) 11 % of the mass
    is unbound (kinetic + Newtonian potential energy > 0; at least 5 % asserted) and 38 % lies
    beyond 3 r90(0). The escaping particles' adaptive h grows (h_max 2.5 r90), so every
    neighbour query widens; the run still completes, in ~70 steps. Conservation: mass exactly;
    momentum to round-off; L_z to round-off (central forces); energy 6.4e-5 of |E_grav|
    measured, bound 2x."""
    G = 6.674e-11
    spin = 1.0e-3
    result = planet_run(
        planet_cache,
        **{
            "time.t_end": 6000.0,
            "time.output_interval": 1000.0,
            "initial.bodies": [{"particles": 300, "spin": [0.0, 0.0, spin]}],
        },
    )
    f, d0, d1 = result.final, result.diagnostics[0], result.diagnostics[-1]
    assert_all_finite(f)
    m, x, v = f["masses"], f["positions"], f["velocities"]
    vcom = (m[:, None] * v).sum(0) / m.sum()
    r = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    np.fill_diagonal(r, np.inf)
    specific = 0.5 * np.sum((v - vcom) ** 2, axis=1) - G * np.sum(m[None, :] / r, axis=1)
    unbound = m[specific > 0].sum() / m.sum()
    assert unbound >= 0.05, unbound
    assert f["smoothing_length"].max() > d0["r90_body0"]
    assert m.sum() == pytest.approx(1.7507e27, rel=1e-12)
    p_scale = m.sum() * np.abs(v).max()
    assert np.linalg.norm([d1[f"momentum_{c}"] for c in "xyz"]) < 1e-12 * p_scale
    assert abs(d1["angular_momentum_z"] / d0["angular_momentum_z"] - 1) < 1e-12
    assert abs(d1["total_energy"] - d0["total_energy"]) / abs(d0["gravitational_energy"]) < 1.3e-4


# =========================================================================== RK45 tolerances


def test_rk45_very_tight_tolerances_complete_and_agree():
    """rtol 1e-12 and 1e-14 (atol 1e-14, 1e-16: at float64's resolution) on the lab tube to
    t = 0.005. No step-size underflow, no hang: the embedded error falls as dt^5, so the error
    control always finds a step. The number of steps grows like rtol^(-1/5) (1e-14 vs 1e-12:
    x2.5, asserted within [1.5, 4]). The two agree to 1e-9 in L1 (round-off level), and rtol
    1e-8 agrees with them to 1e-6 (measured 1.3e-7: its own integration error); energy is
    conserved to 1e-13 (measured 0 and 5e-16)."""
    t = {"time.t_end": 0.005, "time.output_interval": 0.005}
    runs = {
        rt: warpsph.run(load_scene(SOD, {**t, "integrator.rtol": rt, "integrator.atol": rt * 1e-2}))
        for rt in (1e-8, 1e-12, 1e-14)
    }
    ref = runs[1e-12].summary["l1_errors"]
    for rt, rel in ((1e-14, 1e-9), (1e-8, 1e-6)):
        s = runs[rt].summary
        assert_all_finite(runs[rt].final)
        for q in QUANTITIES:
            assert s["l1_errors"][q] == pytest.approx(ref[q], rel=rel), (rt, q)
    for rt in (1e-12, 1e-14):
        assert abs(runs[rt].summary["relative_energy_change"]) < 1e-13
    ratio = runs[1e-14].summary["steps"] / runs[1e-12].summary["steps"]
    assert 1.5 <= ratio <= 4.0, ratio


# The lab tube itself (400 particles) at rtol = atol = 1 and 10: the error control no longer
# limits the step below the stability limit (RK45 has no Courant limit of its own) and with
# output_interval = t_end nothing else does. Measured L1(rho) 0.013484 (rtol 1) and 0.030375
# (rtol 10, 2.4x the lab's), energy error 8e-4 and 4.1e-2; pinned with 15 %. It completes: a
# non-finite attempt is rejected (its error norm is not < 1). With more particles a loose rtol
# can instead stop the run (the test above).
RK45_LOOSE = {1.0: (0.013484, 8.0e-4), 10.0: (0.030375, 4.09e-2)}


def test_rk45_loose_tolerance_that_finds_no_step_stops_naming_the_particle(tmp_path):
    """At 800 particles (h = 0.005) rtol = 0.05 lets an accepted step cool the particle left of
    the contact (particle_id 646; the first right-hand one is 640) to e = 1.9e-10 while its
    de/dt is -1.9e4: every later step size down to 1e-14 t_end gives a stage with e < 0, so a
    non-finite error estimate, and is rejected. The run stops (exit 3) at once instead of
    crawling: the message names the step, time, the underflow and the particle whose energy
    reaches zero within the step; the last good snapshot is kept. (rtol 0.02 at 1600 particles
    instead accepts a step to e < 0, which the bad-state check stops in the same way.)"""
    out = tmp_path / "out"
    scene = load_scene(SOD, {"initial.particles": 800, "hydro.smoothing.length": 0.005, "integrator.rtol": 0.05})
    with pytest.raises(NumericalError) as info:
        warpsph.run(scene, out_dir=out)
    message = str(info.value)
    assert message.startswith("numerical failure at step 141, t = 0.110297: rk45 step size underflow (dt = ")
    assert "error norm nan; internal_energy of particle_id 646 is 1.879e-10 and reaches 0 within " in message
    assert "last good snapshot: " in message
    with h5py.File(message.split("last good snapshot: ")[1]) as f:
        assert f["Header"].attrs["Time"] == pytest.approx(0.11)
        assert np.all(f["PartType0/InternalEnergies"][...] > 0)


@pytest.mark.parametrize("rtol", sorted(RK45_LOOSE))
def test_rk45_very_loose_tolerances_complete_with_bounded_error(rtol):
    scene = load_scene(SOD, {"integrator.rtol": rtol, "integrator.atol": rtol, "time.output_interval": 0.2})
    result = warpsph.run(scene)
    assert_all_finite(result.final)
    l1, energy = RK45_LOOSE[rtol]
    assert result.summary["l1_errors"]["density"] <= 1.15 * l1
    assert abs(result.summary["relative_energy_change"]) <= 1.15 * energy
    assert math.isfinite(result.summary["relative_energy_change"])
