"""Gas planets: builder, relaxation and its cache, lab-file and snapshot import, two-body
placement, a short stability run and a short collision, bad input.

Small particle counts and a few dynamical times keep this file fast; the acceptance runs
(300 and 3000 particles, >= 10 t_dyn) are in benchmarks/planet_acceptance.py's report. Test
planet files are generated here in the lab's format; nothing needs ../shared.
"""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
import warp as wp
import yaml
from conftest import SCENES

from warpsph.config.params import Params
from warpsph.config.scene import load_scene, resolve
from warpsph.errors import SceneError
from warpsph.initial.planet_files import ParticleTable, write_lab_planet
from warpsph.initial.planets import cache_dir, planets_setup
from warpsph.initial.polytrope import build_polytrope, place_particles
from warpsph.model.force_model import ForceModel
from warpsph.model.state import InitialParticles, ParticleState
from warpsph.run import run

G = 6.674e-11
M = 1.7507e27
R = 7.0e7
T_DYN = math.sqrt(R**3 / (G * M))  # 1714 s


def planet_scene(tmp_path, bodies=None, relax_times=0.0, t_end=None, **initial):
    """A planets scene (scene file path in tmp_path, cache in tmp_path/cache) as a Scene."""
    raw = {
        "scene": {"name": "test-planet"},
        "units": {"system": "SI"},
        "initial": {
            "kind": "planets",
            "bodies": bodies or [{"particles": 150}],
            "relax": {
                "dynamical_times": relax_times,
                "max_dynamical_times": relax_times,
                "cache_dir": "cache",
            },  # a fixed length
            **initial,
        },
        "hydro": {"smoothing": {"tolerance": 1e-6}},
        "gravity": {"G": G},
        "time": {"t_end": t_end or T_DYN, "output_interval": (t_end or T_DYN) / 4},
    }
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(raw))
    return load_scene(path)


def sph_density(scene, particles, device="cpu"):
    state = ParticleState(particles, 3, scene["scene"]["precision"], device)
    model = ForceModel(Params.from_scene(scene), state, internal={"G": 1.0})
    model.rhs(state.Y, state.F)
    wp.synchronize()
    return state.density.numpy().copy(), state, model


# --------------------------------------------------------------------------- builder


def test_polytrope_planet_in_internal_units_with_energy_from_sph_density(tmp_path):
    scene = planet_scene(tmp_path)
    setup = planets_setup(scene)
    p, u = setup.particles, setup.units
    assert setup.internal == {"G": 1.0, "length": R}
    assert u.length == R and u.mass == pytest.approx(M) and u.time == pytest.approx(T_DYN)
    assert p.count == 150 and np.all(p.body == 0)
    assert np.sum(p.masses) == pytest.approx(1.0, rel=1e-12)
    assert np.allclose(np.sum(p.masses[:, None] * p.positions, axis=0), 0.0, atol=1e-14)
    assert np.all(p.velocities == 0.0)
    assert np.max(np.linalg.norm(p.positions, axis=1)) < 1.0
    # e = K rho_SPH^(1/n) / (gamma - 1), n = 2.5 (the default 1/(gamma-1)), K of the polytrope
    poly = build_polytrope(2.5, 1.0, 1.0, 1.0)
    rho, _, _ = sph_density(scene, p)
    np.testing.assert_allclose(p.internal_energy, poly.K * rho**0.4 / 0.4, rtol=1e-10)
    # adaptive h was solved together with rho: h = eta (m / rho)^(1/3)
    assert scene["hydro"]["smoothing"]["mode"] == "adaptive"
    np.testing.assert_allclose(p.smoothing_length, 1.2 * (p.masses / rho) ** (1 / 3), rtol=1e-5)


def test_grad_h_pressure_force_is_minus_gradient_of_thermal_energy(tmp_path):
    """At fixed entropy A (p = A rho^gamma) and no viscosity, m_i a_i = -dE_th/dx_i with
    E_th = sum_j m_j A rho_j^(gamma-1)/(gamma-1): the grad-h (Omega) terms make it exact."""
    scene = planet_scene(tmp_path).with_overrides(
        {"hydro.viscosity.alpha": 0.0, "hydro.viscosity.beta": 0.0, "hydro.smoothing.tolerance": 1e-12}
    )
    poly = build_polytrope(2.5, 1.0, 1.0, 1.0)
    n = 120
    x = place_particles(poly, n, 2) + 0.02 * np.random.default_rng(2).standard_normal((n, 3))
    m = np.full(n, 1.0 / n)
    h = 1.2 * (m / np.maximum(poly.density(np.linalg.norm(x, axis=1)), 0.01)) ** (1 / 3)
    init = InitialParticles(x, np.zeros_like(x), m, np.zeros(n), h, np.arange(n))
    rho, state, model = sph_density(scene, init)
    model.use_terms([t for t in model.terms if t is not model.gravity])  # hydro alone
    A, gamma = 0.7, 1.4
    Y = state.Y.numpy().copy()
    Y[:, 6] = A * rho ** (gamma - 1) / (gamma - 1)
    state.Y.assign(Y)
    model.rhs(state.Y, state.F)
    a = state.F.numpy()[:, 3:6].copy()

    def thermal(xp):
        Yp = Y.copy()
        Yp[:, :3] = xp
        state.Y.assign(Yp)
        model.rhs(state.Y, state.F)
        return float(np.sum(m * A * state.density.numpy() ** (gamma - 1) / (gamma - 1)))

    d = 1e-4
    scale = np.abs(a).max()
    for i in (0, 50, 119):
        for k in range(3):
            xp, xm = x.copy(), x.copy()
            xp[i, k] += d
            xm[i, k] -= d
            fd = -(thermal(xp) - thermal(xm)) / (2 * d) / m[i]
            assert abs(fd - a[i, k]) < 1e-5 * scale, (i, k, fd, a[i, k])


# --------------------------------------------------------------------------- relaxation, stability


def test_relaxed_planet_stays_put_and_conserves(tmp_path):
    """150 particles, relaxed 3 t_dyn, then 3 t_dyn undamped: radii within 5 %, energy within
    1e-3 of |E_grav|, momenta to round-off; outputs carry body ids, units and the figure."""
    scene = planet_scene(tmp_path, relax_times=3.0, t_end=3 * T_DYN)
    out = tmp_path / "out"
    result = run(scene, out_dir=out)
    d = result.diagnostics
    first, last = d[0], d[-1]
    assert first["kinetic_energy"] == 0.0
    Eg = abs(first["gravitational_energy"])
    for rec in d:
        assert abs(rec["total_energy"] - first["total_energy"]) <= 1e-3 * Eg
        for key in ("r50_body0", "r90_body0"):
            assert abs(rec[key] / first[key] - 1) <= 0.05, (key, rec["time"], rec[key] / first[key])
    v_esc = math.sqrt(2 * G * M / R)
    dP = np.linalg.norm([last[f"momentum_{c}"] - first[f"momentum_{c}"] for c in "xyz"])
    dL = np.linalg.norm([last[f"angular_momentum_{c}"] - first[f"angular_momentum_{c}"] for c in "xyz"])
    assert dP <= 1e-10 * M * v_esc and dL <= 1e-10 * M * R * v_esc
    # outputs: SI units, body ids in snapshots and frames, diagnostics CSV and PNG
    snaps = sorted((out / "snapshots").glob("*.hdf5"))
    with h5py.File(snaps[-1]) as f:
        assert f["Units"].attrs["Unit length in cgs (U_L)"] == 100.0
        assert np.all(f["PartType0/BodyIDs"][...] == 0)
    assert 'Name="body"' in (out / "frames" / "frame_00000.vtp").read_text(errors="replace")
    assert (out / "diagnostics.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the relaxed planet went to the cache, not into the output folder
    assert len(list((tmp_path / "cache").glob("planet-*.hdf5"))) == 1
    assert not list(out.rglob("planet-*"))


def test_relaxation_cache_is_reused_and_keyed(tmp_path, monkeypatch):
    import warpsph.initial.relax as relax

    scene = planet_scene(tmp_path, bodies=[{"particles": 60}], relax_times=0.5)
    first = planets_setup(scene).particles
    cached = list(cache_dir(Params.from_scene(scene)).glob("planet-*.hdf5"))
    assert len(cached) == 1
    # reuse: no second relaxation, the same particles bit for bit (a run that relaxes starts
    # from what the cache gives later runs, so running a scene twice gives the same files)
    monkeypatch.setattr(relax, "relax_body", lambda *a, **k: pytest.fail("relaxed again instead of reading the cache"))
    again = planets_setup(scene).particles
    for name in ("positions", "velocities", "masses", "internal_energy", "smoothing_length"):
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name), err_msg=name)
    # the cached planet is an ordinary snapshot: usable as a body
    snap_scene = planet_scene(tmp_path, bodies=[{"source": "snapshot", "file": str(cached[0])}])
    snap_setup = planets_setup(snap_scene)
    np.testing.assert_allclose(
        snap_setup.particles.positions * snap_setup.units.length, first.positions * R, rtol=0, atol=1e-12 * R
    )
    monkeypatch.undo()
    # a different planet gets its own entry; cache: false writes nothing
    planets_setup(scene.with_overrides({"initial.bodies": [{"particles": 62}]}))
    assert len(list(cache_dir(Params.from_scene(scene)).glob("planet-*.hdf5"))) == 2
    planets_setup(scene.with_overrides({"initial.bodies": [{"particles": 64}], "initial.relax.cache": False}))
    assert len(list(cache_dir(Params.from_scene(scene)).glob("planet-*.hdf5"))) == 2


# --------------------------------------------------------------------------- imports


def lab_table(n=200, seed=0):
    """A planet in the lab's format: n = 2.5 polytrope positions, continuum rho and p (SI)."""
    poly = build_polytrope(2.5, M, R, G)
    x = place_particles(poly, n, seed) + np.array([1e6, -2e6, 3e6])  # off-centre on purpose
    r = np.linalg.norm(x - np.array([1e6, -2e6, 3e6]), axis=1)
    return ParticleTable(x, np.zeros_like(x), np.full(n, M / n), poly.density(r), poly.pressure(r))


def test_lab_file_import(tmp_path):
    table = lab_table()
    write_lab_planet(tmp_path / "Planet200.dat", table)
    scene = planet_scene(tmp_path, bodies=[{"source": "lab_file", "file": "Planet200.dat"}])
    setup = planets_setup(scene)
    p, u = setup.particles, setup.units
    x = table.positions - table.positions.mean(axis=0)
    assert u.length == pytest.approx(np.max(np.linalg.norm(x, axis=1)), rel=1e-6)
    np.testing.assert_allclose(p.positions * u.length, x, rtol=0, atol=1e-6 * R)
    np.testing.assert_allclose(p.masses * u.mass, table.masses, rtol=1e-6)
    # not relaxed (0 t_dyn): e = p / ((gamma - 1) rho) of the file
    e = table.pressures / (0.4 * table.densities)
    np.testing.assert_allclose(p.internal_energy * u.specific_energy, e, rtol=1e-5)


def test_lab_file_relaxation_keeps_each_adiabat(tmp_path):
    table = lab_table(n=100)
    write_lab_planet(tmp_path / "P.dat", table)
    scene = planet_scene(tmp_path, bodies=[{"source": "lab_file", "file": "P.dat"}], relax_times=0.5)
    p = planets_setup(scene).particles
    rho, _, _ = sph_density(scene, p)
    # e_i = A_i rho_i^(gamma-1)/(gamma-1) with A_i = p_i/rho_i^gamma of the file; internal units
    u = planets_setup(scene).units
    A = table.pressures / table.densities**1.4 / (u.pressure / u.density**1.4)
    np.testing.assert_allclose(p.internal_energy, A * rho**0.4 / 0.4, rtol=1e-5)
    assert np.all(p.velocities == 0.0)


def test_snapshot_import_converts_units(tmp_path):
    """A snapshot written in other units (cgs-like /Units) is read back in SI."""
    from warpsph.config.units import Units
    from warpsph.io.snapshot import write_snapshot

    class Cgs(Units):
        def cgs_factors(self):
            return {"U_M": 1.0, "U_L": 1.0, "U_t": 1.0, "U_I": 1.0, "U_T": 1.0}

    n = 50
    rng = np.random.default_rng(3)
    x_si = rng.uniform(-5e7, 5e7, (n, 3))
    particles = {
        "positions": x_si * 100.0,
        "velocities": np.zeros((n, 3)),
        "masses": np.full(n, M / n * 1000.0),
        "smoothing_length": np.full(n, 1e7 * 100.0),
        "internal_energy": np.full(n, 2.0e11 * 1e4),
        "density": np.ones(n),
        "pressure": np.ones(n),
        "particle_id": np.arange(n),
        "body": None,
    }
    write_snapshot(tmp_path / "s.hdf5", particles, 0.0, 3, Cgs(), {"scene": {"name": "x"}})
    scene = planet_scene(tmp_path, bodies=[{"source": "snapshot", "file": "s.hdf5"}])
    setup = planets_setup(scene)
    p, u = setup.particles, setup.units
    np.testing.assert_allclose(p.positions * u.length, x_si - x_si.mean(axis=0), rtol=1e-12, atol=1e-3)
    assert np.sum(p.masses) * u.mass == pytest.approx(M)
    np.testing.assert_allclose(p.internal_energy * u.specific_energy, 2.0e11, rtol=1e-12)
    np.testing.assert_allclose(p.smoothing_length * u.length, 1e7, rtol=1e-12)


def test_snapshot_of_the_earlier_layout_is_still_imported(tmp_path):
    """Files written before the SWIFT layout (scalar /Header attributes, no Shift, /Units with unit
    names) import as they did: positions as stored, SI from the cgs factors."""
    import h5py

    n = 40
    rng = np.random.default_rng(5)
    x = rng.uniform(-5e7, 5e7, (n, 3))
    with h5py.File(tmp_path / "old.hdf5", "w") as f:
        header = f.create_group("Header")
        header.attrs["Time"] = 0.0
        header.attrs["Dimension"] = 3
        header.attrs["Code"] = "warpsph"
        units = f.create_group("Units")
        for key, value in (
            ("Unit length in cgs (U_L)", 100.0),
            ("Unit mass in cgs (U_M)", 1000.0),
            ("Unit time in cgs (U_t)", 1.0),
        ):
            units.attrs[key] = value
        units.attrs["length_unit"] = "m"
        part = f.create_group("PartType0")
        for name, data in (
            ("Coordinates", x),
            ("Velocities", np.zeros((n, 3))),
            ("Masses", np.full(n, M / n)),
            ("SmoothingLengths", np.full(n, 1e7)),
            ("InternalEnergies", np.full(n, 2e11)),
            ("Densities", np.ones(n)),
            ("Pressures", np.ones(n)),
            ("ParticleIDs", np.arange(n)),
        ):
            part.create_dataset(name, data=data)
    from warpsph.io.snapshot import read_snapshot

    snap = read_snapshot(tmp_path / "old.hdf5")
    assert snap["layout"] == "warpsph-0"
    np.testing.assert_array_equal(snap["positions"], x)
    setup = planets_setup(planet_scene(tmp_path, bodies=[{"source": "snapshot", "file": "old.hdf5"}]))
    p, u = setup.particles, setup.units
    np.testing.assert_allclose(p.positions * u.length, x - x.mean(axis=0), rtol=1e-12, atol=1e-3)


# --------------------------------------------------------------------------- two bodies


def test_two_body_placement_in_centre_of_mass_frame(tmp_path):
    spin = 2e-4
    bodies = [{"particles": 60, "mass": M, "spin": [0.0, 0.0, spin]}, {"particles": 40, "mass": M / 2, "radius": 5e7}]
    d, b = 3.0e8, 1.0e8
    scene = planet_scene(tmp_path, bodies=bodies, separation=d, impact_parameter=b)
    setup = planets_setup(scene)
    p, u = setup.particles, setup.units
    x, v, m = p.positions * u.length, p.velocities * u.velocity, p.masses * u.mass
    assert np.array_equal(np.bincount(p.body), [60, 40])
    assert np.allclose(np.sum(m[:, None] * x, axis=0) / np.sum(m), 0.0, atol=1e-6 * R)
    assert np.allclose(np.sum(m[:, None] * v, axis=0), 0.0, atol=1e-12 * M * 1e4)
    c = [np.sum(m[p.body == k, None] * x[p.body == k], axis=0) / np.sum(m[p.body == k]) for k in (0, 1)]
    w = [np.sum(m[p.body == k, None] * v[p.body == k], axis=0) / np.sum(m[p.body == k]) for k in (0, 1)]
    np.testing.assert_allclose(c[1] - c[0], [math.sqrt(d * d - b * b), b, 0.0], rtol=1e-9)
    v_default = math.sqrt(2 * G * 1.5 * M / d)
    np.testing.assert_allclose(w[1] - w[0], [-v_default, 0.0, 0.0], rtol=1e-9, atol=1e-9)
    # body 0 spins rigidly about its centre: v - w0 = omega x (x - c0)
    sel = p.body == 0
    np.testing.assert_allclose(v[sel] - w[0], np.cross([0.0, 0.0, spin], x[sel] - c[0]), atol=1e-9)
    # a given relative speed and a body offset
    scene2 = scene.with_overrides({"initial.relative_speed": 1.0e4})
    p2 = planets_setup(scene2).particles
    w2 = [
        np.sum(p2.masses[p2.body == k, None] * p2.velocities[p2.body == k], axis=0) / np.sum(p2.masses[p2.body == k])
        for k in (0, 1)
    ]
    assert (w2[0] - w2[1])[0] * u.velocity == pytest.approx(1.0e4, rel=1e-9)


def test_collision_runs_through_contact(tmp_path):
    """2 x 100 particles, oblique impact at about the mutual escape speed from near contact,
    followed through impact: finite, energy within 5e-3 of |E_grav|, angular momentum kept."""
    bodies = [{"particles": 100}, {"particles": 100}]
    t_end = 2.5 * T_DYN
    scene = planet_scene(
        tmp_path, bodies=bodies, relax_times=1.0, t_end=t_end, separation=1.35e8, impact_parameter=5.0e7
    )
    result = run(scene, out_dir=tmp_path / "out")
    d = result.diagnostics
    assert len(list((tmp_path / "cache").glob("planet-*.hdf5"))) == 1  # both bodies share one relaxation
    Eg = abs(d[0]["gravitational_energy"])
    for rec in d:
        assert all(math.isfinite(v) for v in rec.values())
        assert abs(rec["total_energy"] - d[0]["total_energy"]) <= 5e-3 * Eg
    M_tot = 2 * M
    v_esc = math.sqrt(2 * G * M_tot / (2 * R))
    L0 = np.array([d[0][f"angular_momentum_{c}"] for c in "xyz"])
    L1 = np.array([d[-1][f"angular_momentum_{c}"] for c in "xyz"])
    assert abs(L0[2]) > 0.1 * M * 5e7 * v_esc  # an oblique impact carries angular momentum
    assert np.linalg.norm(L1 - L0) <= 1e-10 * M_tot * R * v_esc
    # contact happened: the bodies' particles interpenetrate at the end
    f = result.final
    x0, x1 = f["positions"][f["body"] == 0], f["positions"][f["body"] == 1]
    gap = np.min(np.linalg.norm(x0[:, None] - x1[None], axis=2))
    assert gap < 0.2 * R


# --------------------------------------------------------------------------- scenes and bad input


def test_shipped_scenes_validate():
    planet = load_scene(SCENES / "planet.yaml")
    assert planet["hydro"]["smoothing"]["mode"] == "adaptive"
    body = planet["initial"]["bodies"][0]
    assert (body["particles"], body["mass"], planet["gas"]["gamma"]) == (300, 1.7507e27, 1.4)
    assert planet["time"]["t_end"] >= 10 * T_DYN
    collision = load_scene(SCENES / "collision.yaml")
    init = collision["initial"]
    assert [b["particles"] for b in init["bodies"]] == [300, 300]
    assert init["separation"] > 2 * 5.9e7 and init["impact_parameter"] > 0
    # YAML 1.1 reads 1.7507e27 (no exponent sign) as a string; the loader accepts it
    raw = {
        "scene": {},
        "units": {"system": "SI"},
        "initial": {"kind": "planets", "bodies": [{"mass": "1.7507e27"}]},
        "gravity": {},
        "time": {"t_end": 1.0, "output_interval": 1.0},
    }
    assert resolve(raw)["initial"]["bodies"][0]["mass"] == 1.7507e27


def test_the_medium_and_high_resolution_scenes_are_the_shipped_impact():
    """collision_medium.yaml and collision_hires.yaml are collision.yaml's impact at more
    particles: the same bodies (but for their count), separation, impact parameter, speed, gas,
    hydrodynamics, gravity constant, time and render settings; only the keys listed differ."""

    def flat(node, prefix=""):
        out = {}
        for key, value in node.items():
            if isinstance(value, dict):
                out.update(flat(value, f"{prefix}{key}."))
            elif key == "bodies":
                for i, body in enumerate(value):
                    out.update(flat(body, f"{prefix}bodies.{i}."))
            else:
                out[prefix + key] = value
        return out

    base = flat(load_scene(SCENES / "collision.yaml").data)
    allowed = {
        "collision_medium.yaml": {
            "scene.name",
            "scene.description",
            "output.vtk",
            "initial.bodies.0.particles",
            "initial.bodies.1.particles",
            "integrator.timesteps",
        },
        "collision_hires.yaml": {
            "scene.name",
            "scene.description",
            "output.vtk",
            "initial.bodies.0.particles",
            "initial.bodies.1.particles",
            "initial.relax.max_dynamical_times",
            "gravity.method",
            "integrator.timesteps",
        },
    }
    counts = {"collision_medium.yaml": 3000, "collision_hires.yaml": 50000}
    for name, keys in allowed.items():
        other = flat(load_scene(SCENES / name).data)
        assert other.keys() == base.keys(), name
        changed = {k for k in base if other[k] != base[k]}
        assert changed == keys, (name, changed ^ keys)
        assert other["initial.bodies.0.particles"] == other["initial.bodies.1.particles"] == counts[name]
        assert other["output.vtk"] is False


def _one_line_error(tmp_path, match, **kwargs):
    with pytest.raises(SceneError, match=match) as info:
        planets_setup(planet_scene(tmp_path, **kwargs))
    assert "\n" not in str(info.value)
    return str(info.value)


def test_bad_planet_input_names_key_or_file_and_line(tmp_path):
    msg = _one_line_error(
        tmp_path, r"initial\.bodies\[0\]\.file", bodies=[{"source": "lab_file", "file": "missing.dat"}]
    )
    assert "missing.dat" in msg and "no such" in msg
    (tmp_path / "bad.dat").write_text("1 2 3 0 0 0 1e24 1e3 1e10\n1 2 3 0 0 0 -1e24 1e3 1e10\n")
    msg = _one_line_error(tmp_path, r"bad\.dat: line 2", bodies=[{"source": "lab_file", "file": "bad.dat"}])
    (tmp_path / "junk.hdf5").write_text("not hdf5")
    _one_line_error(
        tmp_path, r"initial\.bodies\[0\]\.file: .*junk\.hdf5", bodies=[{"source": "snapshot", "file": "junk.hdf5"}]
    )
    _one_line_error(
        tmp_path, r"initial\.separation: .*contact", bodies=[{"particles": 30}, {"particles": 30}], separation=8.0e7
    )
    with pytest.raises(SceneError, match=r"initial\.bodies\[0\]\.polytropic_index: must be < 5"):
        planet_scene(tmp_path, bodies=[{"polytropic_index": 5.0}])
    with pytest.raises(SceneError, match=r"initial\.impact_parameter"):
        planet_scene(tmp_path, bodies=[{}, {}], separation=2e8, impact_parameter=3e8)
    with pytest.raises(SceneError, match=r"initial\.bodies\[0\]\.file: required"):
        planet_scene(tmp_path, bodies=[{"source": "lab_file"}])
    with pytest.raises(SceneError, match=r"hydro\.smoothing\.length"):
        planet_scene(tmp_path).with_overrides({"hydro.smoothing.mode": "constant"})


def test_cli_refuses_missing_planet_file_with_one_line_exit_2(tmp_path, capsys):
    from warpsph.cli import main

    scene = planet_scene(tmp_path, bodies=[{"source": "lab_file", "file": "nowhere/Planet300.dat"}])
    code = main([str(scene.path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.count("\n") == 0 and "initial.bodies[0].file" in err and "Planet300.dat" in err
    assert not (tmp_path / "out").exists()


def test_identical_bodies_relax_once_without_cache(tmp_path, monkeypatch):
    import warpsph.initial.relax as relax

    calls = []
    original = relax.relax_body
    monkeypatch.setattr(relax, "relax_body", lambda *a, **k: calls.append(1) or original(*a, **k))
    scene = planet_scene(tmp_path, bodies=[{"particles": 40}, {"particles": 40}], relax_times=0.2, separation=2e8)
    p = planets_setup(scene.with_overrides({"initial.relax.cache": False})).particles
    assert len(calls) == 1 and not (tmp_path / "cache").exists()
    np.testing.assert_allclose(p.internal_energy[p.body == 0], p.internal_energy[p.body == 1])
