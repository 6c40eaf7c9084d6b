"""Hostile input: every class is refused with one bounded line (exit 2) before anything runs or
is written; settings that could never finish are refused by the pre-flight estimate."""

import os
import time

import numpy as np
import pytest
from conftest import SCENES

from warpsph import cli
from warpsph.config import preflight
from warpsph.config.params import Params
from warpsph.config.scene import load_scene, resolve
from warpsph.config.yaml_safe import MAX_FILE_BYTES, loads
from warpsph.errors import SceneError
from warpsph.initial.planet_files import ParticleTable, write_lab_planet
from warpsph.initial.planets import load_body
from warpsph.studies.study import load_study

#: A message line may quote a value, but only cut to about 80 characters: the whole line stays short.
MAX_LINE = 400


def refused(argv, capsys, tmp_path):
    """Run the command line; it must exit 2 with one short line and write nothing."""
    out = tmp_path / "out"
    code = cli.main([*argv, "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and len(err) < MAX_LINE and "Traceback" not in err, err
    assert not out.exists()
    return err


# --------------------------------------------------------------------------- the YAML loader

BOMB = "a: &a [x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}]\n" for i in range(9)
)


@pytest.mark.parametrize(
    "text, expected",
    [
        (BOMB, "anchors and aliases"),  # "billion laughs": 3^9 copies if expanded
        ("gas: &g {gamma: 1.4}\n", "anchors and aliases"),
        ("gas: {gamma: 1.4}\nunits: {<<: *g}\n", "anchors and aliases"),
        ("gas: {gamma: 1.4}\ngas: {gamma: 1.6}\n", "duplicate key 'gas'"),
        ("gas: {gamma: 1.4, gamma: 1.6}\n", "duplicate key 'gamma'"),
        ("gas: {gamma: " + "9" * 400 + "}\n", "an integer of 400 digits"),
        ("initial: {particles: " + "9" * 5000 + "}\n", "an integer of 5000 digits"),  # beyond Python's int-string limit
        ("[" * 5000 + "]" * 5000 + "\n", "nested deeper than"),
        ("gas: {gamma: 1.4\n", "malformed YAML"),
    ],
)
def test_loader_refuses(text, expected, tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    err = refused([str(path)], capsys, tmp_path)
    assert expected in err


def test_special_and_oversized_files_are_not_read(tmp_path, capsys):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    start = time.perf_counter()
    assert "not a regular file" in refused([str(fifo)], capsys, tmp_path)  # would block forever
    assert "not a regular file" in refused(["/dev/zero"], capsys, tmp_path)  # would never end
    assert time.perf_counter() - start < 5.0
    big = tmp_path / "big.yaml"
    big.write_text("# " + "x" * MAX_FILE_BYTES + "\n")
    assert f"at most {MAX_FILE_BYTES} bytes" in refused([str(big)], capsys, tmp_path)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00gas")
    assert "not UTF-8" in refused([str(binary)], capsys, tmp_path)
    assert "no such scene file" in refused([str(tmp_path / "missing.yaml")], capsys, tmp_path)


def test_resolved_scene_round_trips_through_the_strict_loader():
    """The resolved scene the run writes (and resume reads) has no anchors, even where two keys
    hold equal lists."""
    scene = load_scene(SCENES / "collision.yaml")
    assert resolve(loads(scene.to_yaml(), "scene.yaml")) == scene.data


# --------------------------------------------------------------------------- values


@pytest.mark.parametrize(
    "overrides, expected",
    [
        ({"gas.gamma": 10**400}, "gas.gamma: expected a finite number, got an integer of 401 digits"),
        ({"initial.particles": 10**400}, "initial.particles: expected a finite number"),
        ({"gas.gamma": float("inf")}, "expected a finite number"),
        ({"scene.name": "a\x00b"}, "scene.name: printable characters only"),
        ({"scene.name": "run\x1b[2J"}, "scene.name: printable characters only"),
        ({"scene.device": "cpu\n"}, "scene.device: printable characters only"),
        ({"scene.name": "n" * 10_000}, "scene.name: at most 256 characters"),
        ({"render": {"size": "banana"}}, "render.size: expected WIDTHxHEIGHT"),
        ({"render": {"size": "99999x10"}}, "render.size: expected WIDTHxHEIGHT"),
        ({"initial.left.density": 1e308, "initial.x_range": [-10.0, 0.6]}, "initial.left.density: the tube's mass"),
        ({"hydro.smoothing.max_iterations": 10**9}, "hydro.smoothing.max_iterations: must be <= 1000"),
        ({"gas.gamma": "x" * 100_000}, "gas.gamma: expected a number, got 'xxxx"),
        ({"gas.gamma": list(range(100_000))}, "gas.gamma: expected a number, got [0, 1, 2"),
        ({"gas": {("k" * 1000): 1}}, "gas.'kkkk"),
    ],
)
def test_bad_values_one_bounded_line(overrides, expected):
    with pytest.raises(SceneError) as info:
        load_scene(SCENES / "sod.yaml", overrides)
    message = str(info.value)
    assert expected in message and "\n" not in message and len(message) < MAX_LINE, message


def test_render_section_is_validated_at_load(tmp_path, capsys):
    err = refused([str(SCENES / "sod.yaml"), "--set", "render={size: banana}"], capsys, tmp_path)
    assert "render.size" in err and "--size" not in err


def test_set_values_parse_through_the_strict_loader(tmp_path, capsys):
    assert "anchors and aliases" in refused(
        [str(SCENES / "sod.yaml"), "--set", "gas=&a {gamma: 1.4}"], capsys, tmp_path
    )


# --------------------------------------------------------------------------- resource bounds


@pytest.mark.parametrize(
    "overrides, expected",
    [
        ({"initial.particles": 10**12}, "initial.particles: 1000000000000 particles need about"),
        ({"time.output_interval": 1e-12}, "time.output_interval: 1e-12 gives about 2e+11 outputs"),
        ({"time.t_end": 1e300}, "outputs to time.t_end 1e+300; at most 100000"),
        ({"hydro.smoothing.length": 1e-300}, "hydro.smoothing.length: h = 1e-300 allows steps of at most"),
        ({"integrator.method": "leapfrog", "integrator.dt": 1e-300}, "integrator.dt: 1e-300 needs 2e+299 steps"),
        ({"integrator.method": "leapfrog", "integrator.dt": "1e-300"}, "integrator.dt: 1e-300 needs"),
        ({"initial.left.velocity": 1e300}, "allows steps of at most"),
    ],
)
def test_preflight_refuses_before_anything_runs(overrides, expected, tmp_path):
    scene = load_scene(SCENES / "sod.yaml", overrides)
    start = time.perf_counter()
    with pytest.raises(SceneError, match=expected.replace("+", r"\+").replace("(", r"\(")):
        preflight.check_scene(Params.from_scene(scene), tmp_path / "out")
    assert time.perf_counter() - start < 1.0


def test_preflight_disk_estimate(tmp_path, monkeypatch):
    """Outputs that need more disk than is free are refused, naming the estimate and the limit."""
    scene = load_scene(SCENES / "sod.yaml")
    preflight.check_scene(Params.from_scene(scene), tmp_path / "out")  # fits
    monkeypatch.setattr(preflight, "free_disk_bytes", lambda folder: 1000)
    with pytest.raises(
        SceneError, match=r"time.output_interval: 42 outputs of 400 particles need about .* MiB of disk; .* MiB is free"
    ):
        preflight.check_scene(Params.from_scene(scene), tmp_path / "out")


def test_run_refuses_before_writing(tmp_path, capsys):
    """The refusals come before the output folder is made (exit 2, nothing written)."""
    for override in ("initial.particles=1000000000000", "time.output_interval=1e-12", "hydro.smoothing.length=1e-300"):
        refused([str(SCENES / "sod.yaml"), "--set", override], capsys, tmp_path)


def test_study_size_is_bounded(tmp_path):
    values = ", ".join(str(100 + j) for j in range(10))
    keys = [
        "initial.particles",
        "hydro.viscosity.alpha",
        "hydro.viscosity.beta",
        "hydro.viscosity.epsilon",
        "integrator.courant",
        "integrator.rtol",
        "integrator.atol",
        "hydro.smoothing.length",
        "initial.interface",
        "gas.gamma",
        "initial.left.pressure",
        "initial.right.pressure",
    ]
    grid = "\n".join(f"  {k}: [{values}]" for k in keys)  # 10^12 points
    study = tmp_path / "huge.yaml"
    study.write_text(f"scene: {SCENES / 'sod.yaml'}\nsweep:\n{grid}\n")
    start = time.perf_counter()
    with pytest.raises(SceneError, match=r"sweep: 1e\+12 points; a study has at most 10000"):
        load_study(study)
    assert time.perf_counter() - start < 2.0


# --------------------------------------------------------------------------- solver caps


def test_lane_emden_near_five_is_refused_quickly():
    scene = load_scene(SCENES / "planet.yaml", {"initial.bodies": [{"source": "polytrope", "polytropic_index": 4.999}]})
    start = time.perf_counter()
    with pytest.raises(
        SceneError, match=r"initial.bodies\[0\]: the Lane–Emden solution for n = 4.999 has no surface below xi = 200"
    ):
        load_body(Params.from_scene(scene), 0)
    assert time.perf_counter() - start < 15.0  # 2e6 RK4 steps at most (the old bound took hours)


def test_relaxation_refuses_more_steps_than_max_steps():
    from warpsph.config.preflight import check_steps

    with pytest.raises(SceneError, match=r"integrator.max_steps: relaxation .* more than integrator.max_steps 1000"):
        check_steps("relaxation (initial.relax.dynamical_times)", 5.0, 1e-9, 1000)
    check_steps("relaxation", 5.0, 1e-3, 1000)  # 5 / (100 x 1e-3) = 50 steps: fine


# --------------------------------------------------------------------------- planet files


def _lab_scene(tmp_path, positions, masses=None):
    n = len(positions)
    table = ParticleTable(
        positions=np.asarray(positions, dtype=float),
        velocities=np.zeros((n, 3)),
        masses=np.full(n, 1e24) if masses is None else np.asarray(masses, dtype=float),
        densities=np.full(n, 1e3),
        pressures=np.full(n, 1e10),
    )
    write_lab_planet(tmp_path / "p.dat", table)
    path = tmp_path / "scene.yaml"
    path.write_text((SCENES / "planet.yaml").read_text())
    return load_scene(path, {"initial.bodies": [{"source": "lab_file", "file": "p.dat"}]})


RNG = np.random.default_rng(3)


@pytest.mark.parametrize(
    "positions, expected",
    [
        (np.zeros((1, 3)), r"1 particle\(s\); a body needs at least 10"),
        (np.ones((40, 3)), r"40 particles share one position"),
        (
            np.vstack([RNG.normal(size=(30, 3)), RNG.normal(size=(1, 3)).repeat(2, axis=0)]) * 1e7,
            "2 particles share one position",
        ),
        (
            np.vstack([RNG.normal(size=(29, 3)) * 1e7, [[1e308, 0.0, 0.0]]]),
            "a particle position is not finite in the centre-of-mass frame",
        ),
    ],
)
def test_degenerate_lab_planets_are_refused(positions, expected, tmp_path):
    scene = _lab_scene(tmp_path, positions)
    with pytest.raises(SceneError, match=r"initial.bodies\[0\].file: " + expected):
        load_body(Params.from_scene(scene), 0)


@pytest.mark.parametrize("key", ["mass", "radius"])
def test_planets_of_tiny_mass_or_radius_are_refused(key):
    scene = load_scene(SCENES / "planet.yaml", {"initial.bodies": [{"source": "polytrope", key: 1e-300}]})
    with pytest.raises(SceneError, match=r"initial.bodies\[0\]: .*leave floating-point range"):
        load_body(Params.from_scene(scene), 0)


def test_relax_cache_that_cannot_be_written_says_so_once(tmp_path, capsys):
    """An unwritable cache folder gives one notice and no 'cached as'."""
    from warpsph.initial import planets

    blocker = tmp_path / "file"
    blocker.write_text("")
    params = Params.from_scene(load_scene(SCENES / "planet.yaml"))
    body = load_body(params, 0)
    u = planets._body_units(body, params.gravity.G)
    relaxed = planets._to_internal(body, u, params.hydro.smoothing)
    n = len(body.masses)
    ok = planets._write_cached(
        blocker / "sub" / "p.hdf5",
        params,
        body,
        relaxed,
        u,
        "0" * 16,
        {"steps": 1, "dynamical_times": 5.0, "density": np.ones(n), "pressure": np.ones(n)},
    )
    assert ok is False
    assert capsys.readouterr().err.count("could not cache") == 1
