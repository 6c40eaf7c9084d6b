"""Resume is safe: one process per run folder, OUT/scene.yaml must describe the run, and only the
resumable keys may change (--set); non-finite diagnostics end a run with exit 3 and valid JSON."""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, SCENES

import warpsph
from warpsph import cli
from warpsph.errors import Interrupted, SceneError
from warpsph.io.lock import FolderLock
from warpsph.io.snapshot import read_snapshot

# leapfrog, 3 outputs, a checkpoint every 0.005
SMALL = {
    "initial.particles": 60,
    "hydro.smoothing.length": 0.04,
    "time.t_end": 0.02,
    "time.output_interval": 0.01,
    "checkpoints.interval": 0.005,
    "integrator.method": "leapfrog",
}


def small_scene(**extra):
    return warpsph.load_scene(SCENES / "sod.yaml", {**SMALL, **extra})


@pytest.fixture
def interrupted(tmp_path):
    """A run stopped by SIGINT after its 3rd step (a checkpoint is written)."""
    out = tmp_path / "run"
    polls = {"n": 0}

    def stop():
        polls["n"] += 1
        return "SIGINT" if polls["n"] == 3 else None

    with pytest.raises(Interrupted):
        warpsph.run(small_scene(), out_dir=out, should_stop=stop)
    return out


def resume_cli(capsys, out, *extra):
    code = cli.main(["--resume", str(out), "--quiet", *extra])
    return code, capsys.readouterr().err


def test_second_resume_of_a_folder_is_refused(interrupted, capsys):
    held = FolderLock(interrupted)  # as a first resume (or the run itself) holds it
    try:
        code, err = resume_cli(capsys, interrupted)
        assert code == 2 and "another warpsph process is using this folder" in err and err.count("\n") == 1
        # another process is refused too (flock locks are per open file, across processes)
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        proc = subprocess.run(
            [sys.executable, "-m", "warpsph", "--resume", str(interrupted), "--quiet"],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        assert proc.returncode == 2 and "another warpsph process" in proc.stderr
    finally:
        held.release()
    code, err = resume_cli(capsys, interrupted)  # the lock is free again: a stale .lock file does not block
    assert code == 0, err


def test_edited_scene_yaml_is_refused(interrupted, capsys):
    path = interrupted / "scene.yaml"
    path.write_text(path.read_text().replace("gamma: 1.4", "gamma: 1.6"))
    code, err = resume_cli(capsys, interrupted)
    assert code == 2 and f"{path}: gas.gamma differs from the run's checkpoint" in err and err.count("\n") == 1


@pytest.mark.parametrize("text", ["gas: [unclosed\n", "gas: {gamma: 1.4}\ngas: {gamma: 1.4}\n", "\x00\x01", ""])
def test_malformed_scene_yaml_is_refused_before_running(text, interrupted, capsys):
    path = interrupted / "scene.yaml"
    path.write_text(text)
    before = sorted(p.name for p in (interrupted / "snapshots").iterdir())
    code, err = resume_cli(capsys, interrupted)
    assert code == 2 and str(path) in err and "restore it to resume" in err and err.count("\n") == 1, err
    assert sorted(p.name for p in (interrupted / "snapshots").iterdir()) == before  # nothing ran


def test_missing_scene_yaml_is_refused(interrupted, capsys):
    (interrupted / "scene.yaml").unlink()
    code, err = resume_cli(capsys, interrupted)
    assert code == 2 and "no such resolved scene" in err


def test_extending_t_end_on_resume_matches_a_longer_run(tmp_path, capsys):
    """--resume --set time.t_end=LATER continues a finished run; its final state is bit for bit
    that of a run made with the later t_end from the start (same outputs on the way)."""
    out = tmp_path / "run"
    warpsph.run(small_scene(), out_dir=out)
    code, err = resume_cli(capsys, out, "--set", "time.t_end=0.04")
    assert code == 0, err
    direct = tmp_path / "direct"
    warpsph.run(small_scene(**{"time.t_end": 0.04}), out_dir=direct)
    resumed_last, direct_last = (read_snapshot(sorted((d / "snapshots").glob("*.hdf5"))[-1]) for d in (out, direct))
    assert resumed_last["time"] == direct_last["time"] == pytest.approx(0.04)
    for key in ("positions", "velocities", "internal_energy", "density"):
        np.testing.assert_array_equal(resumed_last[key], direct_last[key])
    assert "t_end: 0.04" in (out / "scene.yaml").read_text()
    assert json.loads((out / "summary.json").read_text())["t_end"] == pytest.approx(0.04)


@pytest.mark.parametrize(
    "override, expected",
    [
        ("gas.gamma=1.6", "--set gas.gamma: cannot change on --resume"),
        ("time.output_interval=0.001", "--set time.output_interval: cannot change on --resume"),
        ("integrator.max_steps=1", "integrator.max_steps: 1 is not beyond the checkpoint's step"),
    ],
)
def test_unsafe_changes_on_resume_are_refused(override, expected, interrupted, capsys):
    scene_text = (interrupted / "scene.yaml").read_text()
    code, err = resume_cli(capsys, interrupted, "--set", override)
    assert code == 2 and expected in err and err.count("\n") == 1, err
    assert (interrupted / "scene.yaml").read_text() == scene_text  # refused: nothing rewritten


def test_t_end_before_the_checkpoint_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    warpsph.run(small_scene(), out_dir=out)  # its last checkpoint is the final state's, at t_end = 0.02
    code, err = resume_cli(capsys, out, "--set", "time.t_end=0.012")
    assert code == 2 and re.search(
        r"time.t_end: 0.012 is not after the checkpoint's time 0.02 \(.*checkpoint_\d+.hdf5\)", err
    ), err


def test_non_finite_diagnostics_end_the_run_with_exit_3(tmp_path, capsys, monkeypatch):
    """A total energy that overflows (e.g. a speed of 1e300) is a numerical failure, not a result:
    exit 3 naming step, time and quantity; summary.json stays strict JSON."""
    run_module = sys.modules["warpsph.run"]  # (warpsph.run is also the name of the function)

    real = run_module.diagnostics.conserved
    calls = {"n": 0}

    def overflowing(particles, grav):
        out = real(particles, grav)
        calls["n"] += 1
        if calls["n"] == 2:
            out["kinetic_energy"] = out["total_energy"] = float("inf")
        return out

    monkeypatch.setattr(run_module.diagnostics, "conserved", overflowing)
    out = tmp_path / "run"
    args = sum((["--set", f"{k}={v}"] for k, v in SMALL.items()), [])
    code = cli.main([str(SCENES / "sod.yaml"), *args, "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 3 and "kinetic_energy is inf" in err and "t = 0.01" in err and "last good snapshot" in err, err

    def strict(token):
        raise ValueError(f"not JSON: {token}")

    summary = json.loads((out / "summary.json").read_text(), parse_constant=strict)
    assert summary["status"] == "failed"


def test_summary_json_writes_non_finite_values_as_null(tmp_path):
    from warpsph.io.outputs import _plain

    text = json.dumps(_plain({"a": float("nan"), "b": [np.float64("inf"), 1.0]}), allow_nan=False)
    assert json.loads(text) == {"a": None, "b": [None, 1.0]}


def test_render_names_a_truncated_frame(tmp_path):
    from render.errors import RenderError
    from render.output import RunOutput

    out = tmp_path / "run"
    warpsph.run(small_scene(), out_dir=out)
    frames = sorted((out / "frames").glob("*.vtp"))
    frames[-1].write_bytes(frames[-1].read_bytes()[:500])
    run = RunOutput(out)
    run.read_frame(0)
    with pytest.raises(RenderError, match=rf"{frames[-1].name}: frame {len(frames) - 1} is truncated"):
        run.read_frame(len(frames) - 1)


def test_resume_of_a_folder_that_is_no_run(tmp_path, capsys):
    code, err = resume_cli(capsys, tmp_path / "nothing")
    assert code == 2 and "no such run folder" in err
    with pytest.raises(SceneError, match="no checkpoint to resume from"):
        warpsph.resume(tmp_path)
