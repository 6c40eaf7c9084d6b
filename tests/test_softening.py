"""Fixed gravitational softening (``gravity.softening: <epsilon>``) against GADGET-2's spline.

The reference is written here from GADGET-2 (Springel 2005, MNRAS 364, 1105, eq. 4): the cubic
spline of support h_G = 2.8 epsilon in its own variable u = r / h_G, a Plummer-equivalent
epsilon (the potential at r = 0 is -G m / epsilon), Newtonian from r = h_G on. warpsph writes
the same kernel with support 2h (h = 1.4 epsilon, docs/physics.md), so the two agree only if the
convention is carried through. The particles' own smoothing lengths are chosen far from the
softening, so that a run that still softened by h_i, h_j would fail.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SCENES
from test_gravity import _energy_gradient, _planet_like, evaluate
from test_planets import T_DYN, R, planet_scene
from test_tree_gravity import model_for, random_cloud, relative_errors

from warpsph import cli
from warpsph.config.params import Params
from warpsph.initial.planets import cache_key_text, load_body
from warpsph.run import run

EPSILON = 0.3


def gadget2_pair(r, epsilon, m):
    """(|a|, potential) per unit G on a particle from mass m at distance r (a points to m)."""
    hg = 2.8 * epsilon
    r = np.asarray(r, dtype=np.float64)
    u = r / hg
    with np.errstate(divide="ignore", invalid="ignore"):
        inner_f = (32 / 3 * u - 38.4 * u**3 + 32 * u**4) / hg**2
        outer_f = (64 / 3 * u - 48 * u**2 + 38.4 * u**3 - 32 / 3 * u**4 - 1 / (15 * u**2)) / hg**2
        inner_p = (-2.8 + 16 / 3 * u**2 - 9.6 * u**4 + 6.4 * u**5) / hg
        outer_p = (-3.2 + 1 / (15 * u) + 32 / 3 * u**2 - 16 * u**3 + 9.6 * u**4 - 32 / 15 * u**5) / hg
        force = np.where(u < 0.5, inner_f, np.where(u < 1.0, outer_f, 1.0 / r**2))
        potential = np.where(u < 0.5, inner_p, np.where(u < 1.0, outer_p, -1.0 / r))
    return m * force, m * potential


def gadget2_sum(x, m, epsilon):
    """Accelerations and potentials of every particle (float64), every pair softened alike."""
    dx = x[:, None, :] - x[None, :, :]
    r = np.linalg.norm(dx, axis=2)
    off = ~np.eye(len(m), dtype=bool)
    rs = np.where(off, r, 1.0)
    f, p = gadget2_pair(rs, epsilon, m[None, :])
    unit = np.where((off & (r > 0))[:, :, None], dx / rs[:, :, None], 0.0)
    return -np.sum((f * off)[:, :, None] * unit, axis=1), np.sum(np.where(off, p, 0.0), axis=1)


# inside the inner branch, at the branch boundary (u = 1/2), in the outer branch, at the
# support's edge (u = 1) and beyond it (Newtonian)
SEPARATIONS = (0.0, 0.2, 0.9, 1.4, 2.0, 2.6, 2.8, 3.5, 10.0, 100.0)


@pytest.mark.parametrize("method", ["direct", "tree"])
def test_two_particles_match_the_analytic_softened_force_and_potential(method):
    m = np.array([3.0, 0.7])
    h = np.array([0.01, 3.0]) * EPSILON  # SPH smoothing lengths far from the softening
    direction = np.array([2.0, -1.0, 0.5]) / np.linalg.norm([2.0, -1.0, 0.5])
    missed = []
    for q in SEPARATIONS:
        r = q * EPSILON
        x = np.array([[0.1, 0.2, -0.3], [0.1, 0.2, -0.3] + r * direction])
        a, pot, _ = evaluate(*model_for(x, m, h, method=method, softening=EPSILON))
        f, p = gadget2_pair(r, EPSILON, m[::-1])
        assert np.allclose(a[0], f[0] * direction, rtol=1e-12, atol=1e-14 * abs(f[0])), (q, a[0], f[0])
        assert np.allclose(a[1], -f[1] * direction, rtol=1e-12, atol=1e-14 * abs(f[1])), (q, a[1], f[1])
        assert pot == pytest.approx(p, rel=1e-12), q
        if q >= 2.8:  # Newtonian from the support's edge on
            assert np.linalg.norm(a[0]) == pytest.approx(m[1] / r**2, rel=1e-13)
            assert pot[0] == pytest.approx(-m[1] / r, rel=1e-13)
        elif q > 0:
            assert 0.0 < np.linalg.norm(a[0]) < m[1] / r**2 and pot[0] > -m[1] / r
        adaptive, _, _ = evaluate(*model_for(x, m, h, method=method))
        missed.append(np.max(np.abs(adaptive - a)) / max(np.max(np.abs(a)), 1e-300))
        if q == 0.0:  # coincident: no force, the Plummer-equivalent central potential -G m / epsilon
            assert np.all(a == 0.0) and pot == pytest.approx(-m[::-1] / EPSILON, rel=1e-13)
    # softening by h_i, h_j instead would be far off inside 2 max(h) = 1.8 epsilon
    assert min(missed[1:4]) > 0.05, missed


@pytest.mark.parametrize("method", ["direct", "tree"])
def test_many_particles_against_the_analytic_sum(method):
    """A clump with many pairs inside the softening and mixed SPH h: the direct sum equals the
    reference to round-off, the tree with every node opened too, and the tree at theta 0.5 keeps
    test_tree_gravity's bounds (median force error 4e-3 theta^2, potential 3e-3 theta^2)."""
    x, m, h, _ = random_cloud(400, 4)
    a_ref, pot_ref = gadget2_sum(x, m, EPSILON)

    def errors(**gravity):
        a, pot, _ = evaluate(*model_for(x, m, h, method=method, softening=EPSILON, **gravity))
        return relative_errors(a, a_ref), np.abs(pot - pot_ref) / np.abs(pot_ref)

    force, potential = errors() if method == "direct" else errors(opening_angle=1e-6)
    assert np.max(force) <= 1e-12 and np.max(potential) <= 1e-12, (np.max(force), np.max(potential))
    if method == "tree":
        theta = 0.5
        force, potential = errors(opening_angle=theta)
        assert np.median(force) <= 4e-3 * theta**2 and np.max(potential) <= 3e-3 * theta**2
        assert np.max(force) > 1e-9  # the nodes were approximated


def test_force_is_minus_the_energy_gradient_with_adaptive_h():
    """With a fixed softening E_grav does not depend on h: the force is -dE/dx even with adaptive
    h and no correction term (which the scheme then leaves out: no zeta sum)."""
    x, m, h = _planet_like(120, 2)
    model, state = model_for(x, m, h, "adaptive", method="direct", softening=0.15)
    assert not model.gravity.correction and not model.scheme.zeta and model.fields.get("zeta") is None
    a, _, h_solved = evaluate(model, state, x)
    assert np.ptp(h_solved) > 0.05  # h really varies (all three branches of the spline occur)
    d = 1e-5
    scale = np.abs(a).max()
    for i in (0, 41, 119):
        for k in range(3):
            fd = _energy_gradient(model, state, x, i, k, d) / m[i]
            assert fd == pytest.approx(a[i, k], abs=1e-7 * scale), (i, k)


def planet_run(tmp_path, dt, epsilon_m):
    """A 150-particle planet (unrelaxed: it oscillates), fixed leapfrog step dt [s], 0.3 t_dyn."""
    tmp_path.mkdir()
    scene = planet_scene(tmp_path, t_end=0.3 * T_DYN)
    return run(
        scene.with_overrides(
            {
                "gravity.softening": epsilon_m,
                "integrator.method": "leapfrog",
                "integrator.dt": dt,
                "time.output_interval": 0.05 * T_DYN,
            }
        )
    )


def test_planet_energy_converges_at_second_order(tmp_path):
    """Total energy of a planet with a fixed softening [m, SI scene]: its largest change over the
    run falls by about 4 when dt halves (leapfrog, second order; measured 2.2e-5 of |E_grav| at
    dt = 0.01 t_dyn, ratios 3.87 and 3.93 for two halvings)."""
    epsilon_m = 0.1 * R
    changes = []
    for dt in (0.01 * T_DYN, 0.005 * T_DYN):
        result = planet_run(tmp_path / f"dt{dt:g}", dt, epsilon_m)
        d = result.diagnostics
        E0 = d[0]["total_energy"]
        changes.append(max(abs(r["total_energy"] - E0) for r in d) / abs(d[0]["gravitational_energy"]))
    assert changes[0] < 1e-3, changes
    assert 3.0 < changes[0] / changes[1] < 5.5, changes


def test_softening_reaches_relaxation_and_run_in_internal_units(tmp_path, monkeypatch):
    """Relaxation (the body's units) and the run (the first body's units) both get epsilon / R."""
    from warpsph.terms import self_gravity

    seen = []
    original = self_gravity.SelfGravity.__init__

    def record(self, *args, softening=None, **kwargs):
        seen.append(softening)
        original(self, *args, softening=softening, **kwargs)

    monkeypatch.setattr(self_gravity.SelfGravity, "__init__", record)
    scene = planet_scene(tmp_path, relax_times=0.0, t_end=0.01 * T_DYN)
    run(scene.with_overrides({"gravity.softening": 2.0e6, "initial.relax.cache": False}))
    assert len(seen) >= 2 and all(s == pytest.approx(2.0e6 / R, rel=1e-15) for s in seen), seen


def test_adaptive_is_the_default_and_a_fixed_softening_keys_the_relaxation_cache(tmp_path):
    scene = planet_scene(tmp_path)
    assert scene["gravity"]["softening"] == "adaptive" and Params.from_scene(scene).gravity.softening == "adaptive"
    body = load_body(Params.from_scene(scene), 0)
    adaptive = cache_key_text(Params.from_scene(scene), body)
    assert "softening" not in adaptive  # the keys of planets relaxed before the option stay valid
    keys = {cache_key_text(Params.from_scene(scene.with_overrides({"gravity.softening": e})), body) for e in (1e6, 2e6)}
    assert len(keys) == 2 and adaptive not in keys
    assert Params.from_scene(scene.with_overrides({"gravity.softening": "1.5e6"})).gravity.softening == 1.5e6


@pytest.mark.parametrize(
    "value, expected",
    [
        ("-1e6", "must be > 0"),
        ("0", "must be > 0"),
        (".nan", "expected a finite number"),
        ("-.inf", "expected a finite number"),
        ("1e400", "expected a finite number"),
        ("fixed", "expected 'adaptive' or a number, got 'fixed'"),
        ("Adaptive", "expected 'adaptive' or a number"),
        ("true", "expected 'adaptive' or a number, got True"),
        ("[1, 2]", "expected 'adaptive' or a number"),
        ("{a: 1}", "expected 'adaptive' or a number"),
        ("null", "a value is required"),
    ],
)
def test_bad_softening_exits_2_naming_the_key(value, expected, tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main([str(SCENES / "planet.yaml"), "--out", str(out), "--quiet", "--set", f"gravity.softening={value}"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"gravity.softening: {expected}" in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()
