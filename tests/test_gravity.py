"""Self-gravity: the Warp direct sum (15)-(16) against independent float64 references.

References written here in numpy from docs/physics.md: the softened force phi'(r, h) and potential
phi(r, h) of the M4 kernel (Price & Monaghan 2007), the pair sum with phi' averaged over h_i and
h_j, Newton's law beyond the softening, the analytic field of a uniform sphere, and energy
consistency: the force is minus the gradient of the softened potential energy, with adaptive h
only once the Price & Monaghan (2007) correction terms are included.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import warp as wp
from conftest import ROOT

from warpsph.config.params import Params
from warpsph.config.scene import Scene, resolve
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState

# --------------------------------------------------------------------------- numpy references


def phi_prime(r, h):
    """eq. (16): dphi/dr per unit G m."""
    R = r / h
    inner = (4 / 3 * R - 6 / 5 * R**3 + 0.5 * R**4) / h**2
    with np.errstate(divide="ignore", invalid="ignore"):
        middle = (8 / 3 * R - 3 * R**2 + 6 / 5 * R**3 - R**4 / 6 - 1 / (15 * R**2)) / h**2
        outer = 1.0 / r**2
    return np.where(R < 1, inner, np.where(R < 2, middle, outer))


def phi(r, h):
    """Softened potential per unit G m (docs/physics.md), -> -1/r for R >= 2."""
    R = r / h
    inner = (2 / 3 * R**2 - 3 / 10 * R**4 + R**5 / 10 - 7 / 5) / h
    with np.errstate(divide="ignore", invalid="ignore"):
        middle = (4 / 3 * R**2 - R**3 + 3 / 10 * R**4 - R**5 / 30 - 8 / 5 + 1 / (15 * R)) / h
        outer = -1.0 / r
    return np.where(R < 1, inner, np.where(R < 2, middle, outer))


def direct_sum(x, m, h, G=1.0):
    """a_i = -(G/2) sum_j m_j [phi'(r,h_i) + phi'(r,h_j)] x_ij/r, potential_i likewise (float64)."""
    x = np.asarray(x, dtype=np.float64)
    dx = x[:, None, :] - x[None, :, :]
    r = np.linalg.norm(dx, axis=2)
    off = ~np.eye(len(m), dtype=bool)
    hi, hj = h[:, None] * np.ones_like(r), np.ones_like(r) * h[None, :]
    rs = np.where(off, r, 1.0)
    fr = 0.5 * (phi_prime(rs, hi) + phi_prime(rs, hj))
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where((off & (r > 0))[:, :, None], dx / rs[:, :, None], 0.0)
    a = -G * np.sum((m[None, :] * fr * off)[:, :, None] * unit, axis=1)
    pot = G * np.sum(np.where(off, m[None, :] * 0.5 * (phi(rs, hi) + phi(rs, hj)), 0.0), axis=1)
    return a, pot


# --------------------------------------------------------------------------- Warp side


def gravity_model(x, m, h, mode="constant", precision="float64", energy=None, tolerance=1e-12):
    """ForceModel of a planet scene (G = 1 internal units) over the given particles.

    With zero internal energy and velocity the hydro terms vanish, so F[:, 3:6] is gravity alone.
    """
    raw = {
        "scene": {"precision": precision},
        "units": {"system": "SI"},
        "initial": {"kind": "planets", "bodies": [{}]},
        "hydro": {
            "smoothing": {"mode": mode, "length": 1.0, "tolerance": tolerance, "max_iterations": 100},
            "viscosity": {"alpha": 0.0, "beta": 0.0},
        },
        "gravity": {"method": "direct"},  # these tests are about the direct sum (auto: tree from 1000)
        "time": {"t_end": 1.0, "output_interval": 1.0},
    }
    scene = Scene(resolve(raw))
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
    return ForceModel(Params.from_scene(scene), state, internal={"G": 1.0}), state


def evaluate(model, state, positions=None):
    """(acceleration, potential, h) at ``positions`` (host copies)."""
    if positions is not None:
        Y = state.Y.numpy().copy()
        Y[:, :3] = positions
        state.Y.assign(Y)
    model.rhs(state.Y, state.F)
    wp.synchronize()
    return (
        state.F.numpy()[:, 3:6].astype(np.float64).copy(),
        model.gravity.potential.numpy().astype(np.float64).copy(),
        state.smoothing_length.numpy().astype(np.float64).copy(),
    )


def clustered(n, seed):
    """Positions where many pairs lie inside the softening: a Plummer-like clump plus a few far ones."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal((n, 3)) * rng.uniform(0.2, 1.0, (n, 1))
    x[: n // 10] *= 8.0
    return x


# --------------------------------------------------------------------------- tests


def test_direct_sum_matches_numpy_float64():
    """Per-particle h (0.05-0.6) so all three branches of (16) and mixed-h pairs occur."""
    n = 160
    x = clustered(n, 1)
    rng = np.random.default_rng(2)
    m = rng.uniform(0.5, 2.0, n) / n
    h = rng.uniform(0.05, 0.6, n)
    model, state = gravity_model(x, m, h)
    a, pot, _ = evaluate(model, state)
    a_ref, pot_ref = direct_sum(x, m, h)
    err = np.max(np.linalg.norm(a - a_ref, axis=1)) / np.max(np.linalg.norm(a_ref, axis=1))
    assert err <= 1e-6, err
    assert np.max(np.abs(pot - pot_ref)) / np.max(np.abs(pot_ref)) <= 1e-6
    # and E_grav = 1/2 sum_i m_i potential_i
    assert model.gravity.energy() == pytest.approx(0.5 * np.sum(m * pot_ref), rel=1e-10)


def test_direct_sum_float32_close_to_float64_reference():
    n = 120
    x = clustered(n, 3)
    m = np.full(n, 1.0 / n)
    h = np.random.default_rng(4).uniform(0.05, 0.6, n)
    model, state = gravity_model(x, m, h, precision="float32")
    a, pot, _ = evaluate(model, state)
    a_ref, pot_ref = direct_sum(x.astype(np.float32).astype(np.float64), m, h.astype(np.float32).astype(np.float64))
    err = np.max(np.linalg.norm(a - a_ref, axis=1)) / np.max(np.linalg.norm(a_ref, axis=1))
    assert err <= 2e-5, err
    assert np.max(np.abs(pot - pot_ref)) / np.max(np.abs(pot_ref)) <= 2e-5


def test_newton_beyond_twice_the_softening_and_softer_inside():
    """Two particles: exactly G m / r^2 and -G m / r once r >= 2 max(h_i, h_j) (R >= 2)."""
    h = np.array([0.5, 0.25])
    m = np.array([3.0, 0.7])
    for r in (1.0, 1.3, 4.0, 25.0):
        x = np.array([[0.0, 0.0, 0.0], [r, 0.0, 0.0]])
        model, state = gravity_model(x, m, h)
        a, pot, _ = evaluate(model, state)
        assert a[0, 0] == pytest.approx(m[1] / r**2, rel=1e-13)
        assert a[1, 0] == pytest.approx(-m[0] / r**2, rel=1e-13)
        assert pot[0] == pytest.approx(-m[1] / r, rel=1e-13)
        assert np.all(a[:, 1:] == 0.0)
    # inside the softening the force is below Newton's and tends to 0 at r -> 0
    for r in (0.01, 0.3, 0.9):
        x = np.array([[0.0, 0.0, 0.0], [r, 0.0, 0.0]])
        a, pot, _ = evaluate(*gravity_model(x, m, h))
        assert 0.0 < a[0, 0] < m[1] / r**2
        assert pot[0] > -m[1] / r
    # coincident particles: no force, finite potential -G m 1.4 (1/h_i + 1/h_j)/2
    x = np.zeros((2, 3))
    a, pot, _ = evaluate(*gravity_model(x, m, h))
    assert np.all(a == 0.0)
    assert pot[0] == pytest.approx(-m[1] * 0.7 * (1 / h[0] + 1 / h[1]), rel=1e-13)


def test_uniform_sphere_field():
    """A cubic lattice filling a sphere of radius R: g = G M r / R^3 inside, G M / r^2 outside.

    Zero-mass probes sample the field; the lattice sphere's volume N a^3 fixes R. Inside, the
    lattice graininess at the softening scale (h = spacing) and the stair-cased surface leave
    about 1 %; outside (r >= 1.5 R) the multipoles of a cube-symmetric lattice fall fast.
    """
    a_lat = 0.1
    g = np.arange(-12, 13) * a_lat
    X = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    X = X[np.linalg.norm(X, axis=1) <= 1.0]
    n_sphere = len(X)
    M = 1.0
    R = (3 * n_sphere * a_lat**3 / (4 * math.pi)) ** (1 / 3)
    rng = np.random.default_rng(5)
    radii = np.array([0.3, 0.5, 0.7, 1.5, 2.0, 3.0])
    dirs = rng.standard_normal((len(radii), 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    probes = radii[:, None] * dirs
    x = np.concatenate([X, probes])
    m = np.concatenate([np.full(n_sphere, M / n_sphere), np.zeros(len(radii))])
    h = np.full(len(m), a_lat)
    a, pot, _ = evaluate(*gravity_model(x, m, h))
    a_probe = a[n_sphere:]
    expected = np.where(radii < R, M * radii / R**3, M / radii**2)
    radial = -np.sum(a_probe * dirs, axis=1)
    tangential = np.linalg.norm(a_probe + radial[:, None] * dirs, axis=1)
    inside = radii < R
    assert np.all(np.abs(radial[inside] / expected[inside] - 1) < 0.02), radial / expected
    assert np.all(np.abs(radial[~inside] / expected[~inside] - 1) < 2e-3), radial / expected
    assert np.all(tangential < 0.02 * expected)
    # potential outside: -G M / r
    assert np.all(np.abs(pot[n_sphere:][~inside] * radii[~inside] / -M - 1) < 2e-3)


def test_pair_forces_antisymmetric_total_momentum_zero():
    n = 200
    x = clustered(n, 6)
    rng = np.random.default_rng(7)
    m = rng.uniform(0.5, 2.0, n) / n
    h = rng.uniform(0.05, 0.6, n)
    a, _, _ = evaluate(*gravity_model(x, m, h))
    total = np.sum(m[:, None] * a, axis=0)
    scale = np.sum(m * np.linalg.norm(a, axis=1))
    assert np.all(np.abs(total) <= 1e-14 * scale), total / scale


def _energy_gradient(model, state, x, i, k, d):
    """-(dE_grav / dx_ik) by central differences (h re-solved at each position when adaptive)."""
    values = []
    for s in (1.0, -1.0):
        xp = x.copy()
        xp[i, k] += s * d
        evaluate(model, state, xp)
        values.append(model.gravity.energy())
    return -(values[0] - values[1]) / (2 * d)


def _planet_like(n, seed):
    from warpsph.initial.polytrope import build_polytrope, place_particles

    poly = build_polytrope(2.5, 1.0, 1.0, 1.0)
    x = place_particles(poly, n, seed)
    x += 0.02 * np.random.default_rng(seed).standard_normal(x.shape)
    m = np.full(n, 1.0 / n)
    rho = np.maximum(poly.density(np.linalg.norm(x, axis=1)), 0.01)
    return x, m, 1.2 * (m / rho) ** (1 / 3)


def test_force_is_minus_gradient_of_energy_fixed_softening():
    x, m, h = _planet_like(120, 1)
    model, state = gravity_model(x, m, h)
    a, _, _ = evaluate(model, state, x)
    d = 1e-5
    for i in (0, 37, 119):
        for k in range(3):
            fd = _energy_gradient(model, state, x, i, k, d) / m[i]
            assert fd == pytest.approx(a[i, k], abs=1e-7 * np.abs(a).max())


def test_adaptive_softening_correction_makes_force_the_energy_gradient():
    """With h_i = eta (m/rho_i)^(1/3) the energy also changes through h; the Price & Monaghan
    (2007) terms, zeta_i = dh_i/drho_i sum_{j != i} m_j dphi(r_ij, h_i)/dh_i, account for it.

    Central differences with d = 1e-4 have an O(d^2) error ~1e-8 here; without the correction the
    force misses the gradient by percents (checked, so that the test cannot pass vacuously)."""
    x, m, h = _planet_like(150, 3)
    model, state = gravity_model(x, m, h, mode="adaptive")
    a, _, h_solved = evaluate(model, state, x)
    d = 1e-4
    scale = np.abs(a).max()
    worst = 0.0
    fds = {}
    for i in (0, 10, 77, 149):
        for k in range(3):
            fds[i, k] = _energy_gradient(model, state, x, i, k, d) / m[i]
            worst = max(worst, abs(fds[i, k] - a[i, k]) / scale)
    assert worst < 2e-6, worst
    model.gravity.correction = False
    a_plain, _, _ = evaluate(model, state, x)
    miss = max(abs(fds[key] - a_plain[key]) / scale for key in fds)
    assert miss > 1e-3, miss


def test_gravity_code_only_for_scenes_with_gravity():
    """A shock tube never imports (so never compiles) the gravity module."""
    code = (
        "import sys, warp as wp; wp.config.quiet = True\n"
        "from warpsph.config.scene import load_scene\n"
        "from warpsph.run import run\n"
        "scene = load_scene('scenes/sod.yaml', {'time.t_end': 0.002, 'time.output_interval': 0.002})\n"
        "run(scene)\n"
        "assert 'warpsph.terms.self_gravity' not in sys.modules and 'warpsph.kernels.gravity' not in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
