"""Scene validation and the command line, end to end.

Bad input: one line naming the key path (or file) and what is allowed, exit 2, no traceback,
nothing written. A numerical failure: step, time and quantity named, exit 3, last snapshot kept.
"""

import json
import os
import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest
from conftest import ROOT, SCENES

from warpsph import cli

SOD = (SCENES / "sod.yaml").read_text()


def run_cli(capsys, *args):
    code = cli.main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.err


def write(tmp_path, text, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


BAD_SCENES = {
    "malformed": ("scene: [unclosed\n", "malformed YAML at line"),
    "not a mapping": ("- 1\n- 2\n", "expected a mapping of sections"),
    "empty": ("", "empty"),
    "unknown section": (SOD + "\ngravty: {G: 1.0}\n", "gravty: unknown key (did you mean 'gravity'?)"),
    "unknown key": (
        SOD.replace("alpha: 1.0 ", "alpah: 1.0 "),
        "hydro.viscosity.alpah: unknown key (did you mean 'alpha'?)",
    ),
    "wrong type": (
        SOD.replace("particles: 400", "particles: many"),
        "initial.particles: expected an integer, got 'many'",
    ),
    "out of range": (SOD.replace("gamma: 1.4", "gamma: 0.9"), "gas.gamma: must be > 1"),
    "negative density": (SOD.replace("density: 0.25", "density: -0.25"), "initial.right.density: must be > 0"),
    "zero particles": (SOD.replace("particles: 400", "particles: 0"), "initial.particles: must be >= 4"),
    "bad choice": (
        SOD.replace("method: rk45", "method: euler"),
        "integrator.method: expected one of leapfrog, rk4, rk45, got 'euler'",
    ),
    "interface outside": (SOD.replace("interface: 0.0", "interface: 0.9"), "initial.interface: must lie inside"),
    "missing t_end": (SOD.replace("t_end: 0.2", ""), "time.t_end: missing required key"),
    "nan value": (SOD.replace("t_end: 0.2", "t_end: .nan"), "time.t_end: expected a finite number"),
    "python tag (unsafe yaml)": (SOD + "\nextra: !!python/object/apply:os.system ['true']\n", "malformed YAML"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_bad_scene_exit_2_one_line_nothing_written(case, tmp_path, capsys):
    text, expected = BAD_SCENES[case]
    path = write(tmp_path, text)
    out = tmp_path / "out"
    code, err = run_cli(capsys, path, "--out", out, "--quiet")
    assert code == 2
    assert expected in err, err
    assert err.count("\n") == 1 and err.startswith("warpsph: error: ")
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    "override, expected",
    [
        ("hydro.viscosity.beta=-1", "hydro.viscosity.beta: must be >= 0"),
        ("hydro.viscosty.beta=1", "hydro.viscosty: unknown key (did you mean 'viscosity'?)"),
        ("time.t_end", "--set time.t_end: expected section.key=value"),
        ("initial.particles=[1", "the value is not valid YAML"),
        ("integrator.dt=0.001", "integrator.dt: rk45 chooses its own step"),
    ],
)
def test_bad_override(override, expected, tmp_path, capsys):
    out = tmp_path / "out"
    code, err = run_cli(capsys, SCENES / "sod.yaml", "--out", out, "--set", override, "--quiet")
    assert code == 2 and expected in err, err
    assert not out.exists()


def test_missing_scene_file(tmp_path, capsys):
    code, err = run_cli(capsys, tmp_path / "nope.yaml", "--quiet")
    assert code == 2 and "no such scene file" in err


@pytest.mark.parametrize("value", ["zero", "0", "-2", "1.5"])
def test_bad_thread_count_exit_2_nothing_written(value, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("WARPSPH_THREADS", value)
    out = tmp_path / "out"
    code, err = run_cli(capsys, SCENES / "sod.yaml", "--out", out, "--quiet")
    assert code == 2 and err.count("\n") == 1 and "WARPSPH_THREADS must be a positive integer" in err
    assert not out.exists()


def test_existing_output_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "precious.txt").write_text("keep me")
    code, err = run_cli(
        capsys,
        SCENES / "sod.yaml",
        "--out",
        out,
        "--quiet",
        "--set",
        "time.t_end=0.01",
        "--set",
        "time.output_interval=0.01",
    )
    assert code == 2 and "exists and is not empty" in err
    assert (out / "precious.txt").read_text() == "keep me"


def test_unstable_fixed_dt_refused_before_writing(tmp_path, capsys):
    """Leapfrog at dt = 0.005 on the lab tube is 4.3x the Courant limit (it blows up at 3.9x)."""
    out = tmp_path / "out"
    code, err = run_cli(
        capsys,
        SCENES / "sod.yaml",
        "--out",
        out,
        "--quiet",
        "--set",
        "integrator.method=leapfrog",
        "--set",
        "integrator.dt=0.005",
    )
    assert code == 2 and "Courant limit" in err and "allow_unstable_dt" in err
    assert not out.exists()


def test_numerical_failure_exit_3_keeps_last_snapshot(tmp_path, capsys):
    out = tmp_path / "out"
    code, err = run_cli(
        capsys,
        SCENES / "sod.yaml",
        "--out",
        out,
        "--quiet",
        "--set",
        "integrator.method=leapfrog",
        "--set",
        "integrator.dt=0.005",
        "--set",
        "integrator.allow_unstable_dt=true",
    )
    assert code == 3
    assert "numerical failure at step 7, t = 0.035: internal_energy" in err
    assert "last good snapshot" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    last = sorted((out / "snapshots").glob("*.hdf5"))[-1]
    with h5py.File(last) as f:
        assert f["Header"].attrs["Time"] == pytest.approx(0.03)
        assert np.all(np.isfinite(f["PartType0/InternalEnergies"][...]))


def test_cli_end_to_end_outputs_read_back(tmp_path):
    """A real subprocess, as a user runs it; the frames open in pyvista, the snapshot in h5py."""
    pv = pytest.importorskip("pyvista")
    out = tmp_path / "run"
    env = dict(os.environ)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "warpsph",
            str(SCENES / "sod.yaml"),
            "--out",
            str(out),
            "--set",
            "time.t_end=0.02",
            "--set",
            "time.output_interval=0.01",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "L1 vs exact" in proc.stdout and "400 particles" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] > 0 and summary["t_end"] == pytest.approx(0.02)
    assert set(summary["wall_time_s"]) >= {"startup", "stepping"}
    assert summary["particle_updates_per_s"] > 0
    assert set(summary["l1_errors"]) == {"density", "velocity", "pressure", "internal_energy"}
    # resolved scene
    assert "sound_speed: report" in (out / "scene.yaml").read_text()
    # snapshots: SWIFT layout
    snaps = sorted((out / "snapshots").glob("snapshot_*.hdf5"))
    assert len(snaps) == 3
    with h5py.File(snaps[-1]) as f:
        assert f["Header"].attrs["Time"] == pytest.approx(0.02)
        assert f["Header"].attrs["Dimension"] == 1
        assert f["Header"].attrs["NumPart_Total"][0] == 400
        assert "Unit length in cgs (U_L)" in f["Units"].attrs
        for name in (
            "Coordinates",
            "Velocities",
            "Masses",
            "SmoothingLengths",
            "InternalEnergies",
            "Densities",
            "Pressures",
            "ParticleIDs",
        ):
            assert len(f["PartType0"][name]) == 400
        assert f["Parameters"].attrs["initial:particles"] == b"400"
        rho = f["PartType0/Densities"][...]
    # frames: a time series
    reader = pv.get_reader(str(out / "frames.pvd"))
    assert len(reader.time_values) == 3
    reader.set_active_time_value(reader.time_values[-1])
    mesh = reader.read()[0]
    for name in ("density", "pressure", "internal_energy", "velocity", "mass", "smoothing_length", "particle_id"):
        assert name in mesh.point_data
    assert mesh.point_data["velocity"].shape == (400, 3)
    assert np.allclose(mesh.point_data["density"], rho)
