"""Long runs lose nothing: checkpoints, resume, signals, determinism, safe output, bad files."""

import errno
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import ROOT, SCENES
from helpers import stop_at

import warpsph
from warpsph.errors import Interrupted, OutputError, SceneError
from warpsph.io import checkpoint as ck
from warpsph.io.snapshot import read_snapshot

# short lab-tube runs: t_end 0.05 with outputs every 0.01 and a checkpoint every 0.005
BASE = {"time.t_end": 0.05, "time.output_interval": 0.01, "checkpoints.interval": 0.005}


def scene(**extra):
    return warpsph.load_scene(SCENES / "sod.yaml", {**BASE, **extra})


def files_of(folder):
    """Every output file's bytes, except the wall-clock figures of summary.json."""
    out = {}
    for path in sorted(Path(folder).rglob("*")):
        if path.is_file() and "checkpoints" not in path.parts:
            rel = str(path.relative_to(folder))
            data = path.read_bytes()
            if rel == "summary.json":
                s = json.loads(data)
                for k in ("wall_time_s", "particle_updates_per_s", "cost_per_particle_step_s", "resumed_from"):
                    s.pop(k, None)
                data = json.dumps(s, sort_keys=True).encode()
            out[rel] = data
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted runs, for each integrator."""
    refs = {}
    for method in ("rk45", "leapfrog"):
        out = tmp_path_factory.mktemp(f"ref_{method}") / "run"
        warpsph.run(scene(**{"integrator.method": method}), out_dir=out)
        refs[method] = out
    return refs


@pytest.mark.parametrize("method", ["rk45", "leapfrog"])
@pytest.mark.parametrize("stop_step", [1, 4, 11])
def test_resume_is_bitwise_identical(method, stop_step, reference, tmp_path):
    """Stopped after ``stop_step`` steps (4 is right after an output for rk45, 11 between), then
    resumed: every frame, snapshot and the diagnostics equal the uninterrupted run's bytes."""
    out = tmp_path / "run"
    with pytest.raises(Interrupted) as info:
        warpsph.run(scene(**{"integrator.method": method}), out_dir=out, should_stop=stop_at(stop_step))
    assert "--resume" in str(info.value)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["reason"] == "SIGINT"
    result = warpsph.resume(out)
    assert result.summary["status"] == "completed"
    assert files_of(out) == files_of(reference[method])


def test_crash_mid_output_resumes_identically(reference, tmp_path, monkeypatch):
    """A crash after a frame was written but before its snapshot: the resumed run rewrites that
    output and ends identical to the uninterrupted one."""
    import warpsph.io.outputs as outputs

    real = outputs.SnapshotWriter.write
    calls = {"n": 0}

    def failing(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 4:
            raise RuntimeError("simulated crash while writing a snapshot")
        return real(*args, **kwargs)

    out = tmp_path / "run"
    monkeypatch.setattr(outputs.SnapshotWriter, "write", failing)
    with pytest.raises(RuntimeError, match="simulated crash"):
        warpsph.run(scene(), out_dir=out)
    monkeypatch.setattr(outputs.SnapshotWriter, "write", real)
    assert len(list((out / "checkpoints").glob("*.hdf5"))) >= 1
    warpsph.resume(out)
    assert files_of(out) == files_of(reference["rk45"])


def test_checkpoints_pruned_and_atomic(tmp_path, monkeypatch):
    out = tmp_path / "run"
    warpsph.run(scene(**{"checkpoints.keep": 2}), out_dir=out)
    kept = sorted((out / "checkpoints").glob("*.hdf5"))
    assert len(kept) == 2
    good = ck.read_checkpoint(kept[-1])
    # a crash in the middle of writing the next checkpoint leaves the newest one intact
    real_dataset = ck._dataset

    def crash(group, name, data):
        if name == "F":
            raise OSError(errno.EIO, "simulated I/O error mid-write")
        return real_dataset(group, name, data)

    monkeypatch.setattr(ck, "_dataset", crash)
    good.step += 1
    with pytest.raises(OSError):
        ck.write_checkpoint(out / "checkpoints", good, keep=2)
    assert sorted((out / "checkpoints").glob("*.hdf5")) == kept  # nothing new, nothing pruned
    assert not list((out / "checkpoints").glob(".*tmp"))  # no temporary left behind
    assert ck.read_checkpoint(kept[-1]).step == good.step - 1


def test_resume_skips_a_corrupt_newest_checkpoint(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(Interrupted):
        warpsph.run(scene(), out_dir=out, should_stop=stop_at(9))
    newest = sorted((out / "checkpoints").glob("*.hdf5"))[-1]
    newest.write_bytes(newest.read_bytes()[:100])  # truncated by a crash of the file system
    assert ck.latest_valid(out / "checkpoints").path != newest
    assert warpsph.resume(out).summary["status"] == "completed"


def test_same_scene_twice_gives_identical_files(reference, tmp_path):
    out = tmp_path / "again"
    warpsph.run(scene(), out_dir=out)
    assert files_of(out) == files_of(reference["rk45"])


def test_full_disk_names_the_path_and_keeps_the_checkpoint(tmp_path, monkeypatch):
    import warpsph.io.outputs as outputs

    real = outputs.atomic_write_text
    calls = {"n": 0}

    def full(path, text, *options):
        if str(path).endswith("diagnostics.csv"):
            calls["n"] += 1
            if calls["n"] == 4:
                raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, text, *options)

    monkeypatch.setattr(outputs, "atomic_write_text", full)
    out = tmp_path / "run"
    with pytest.raises(OutputError) as info:
        warpsph.run(scene(), out_dir=out)
    message = str(info.value)
    assert "diagnostics.csv" in message and "No space left on device" in message
    last = message.split("last complete checkpoint: ")[1]
    assert ck.read_checkpoint(last).step > 0


def test_output_folder_that_cannot_be_created(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    from warpsph import cli

    code = cli.main([str(SCENES / "sod.yaml"), "--out", str(blocker / "out"), "--quiet"])
    err = capsys.readouterr().err
    # an output the operating system refuses to create is an output that cannot be written: exit 4
    assert code == 4 and f"cannot create the output folder {blocker / 'out'}" in err and err.count("\n") == 1


def _start(args, cwd):
    return subprocess.Popen(
        [sys.executable, "-m", "warpsph", *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _wait_for(path, proc, timeout=120):
    deadline = time.time() + timeout
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline
        time.sleep(0.05)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_writes_checkpoint_then_resume_completes(sig, code, tmp_path):
    out = tmp_path / "run"
    args = [
        str(SCENES / "sod.yaml"),
        "--out",
        str(out),
        "--quiet",
        "--set",
        "initial.particles=3200",
        "--set",
        "hydro.smoothing.length=0.00125",
    ]
    proc = _start(args, ROOT)
    _wait_for(out / "frames" / "frame_00001.vtp", proc)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stderr
    assert f"interrupted by {sig.name}" in stderr and "--resume" in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and Path(summary["checkpoint"]).exists()
    done = subprocess.run(
        [sys.executable, "-m", "warpsph", "--resume", str(out), "--quiet"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"


def test_second_signal_stops_at_once(tmp_path):
    out = tmp_path / "run"
    args = [
        str(SCENES / "sod.yaml"),
        "--out",
        str(out),
        "--quiet",
        "--set",
        "initial.particles=25600",
        "--set",
        "hydro.smoothing.length=0.00015625",
    ]
    proc = _start(args, ROOT)
    _wait_for(out / "frames" / "frame_00000.vtp", proc)
    proc.send_signal(signal.SIGINT)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert "interrupted" in stderr


@pytest.mark.parametrize(
    "make, expected",
    [
        (lambda p: p.write_text("not hdf5"), "not an HDF5 file"),
        (lambda p: h5py.File(p, "w").close(), "not a snapshot"),
    ],
)
def test_bad_snapshot_files_rejected(make, expected, tmp_path):
    path = tmp_path / "snap.hdf5"
    make(path)
    with pytest.raises(SceneError, match=expected):
        read_snapshot(path)


def test_truncated_and_non_finite_snapshots_rejected(reference, tmp_path):
    good = sorted((reference["rk45"] / "snapshots").glob("*.hdf5"))[-1]
    cut = tmp_path / "cut.hdf5"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(SceneError, match=str(cut)):
        read_snapshot(cut)
    bad = tmp_path / "nan.hdf5"
    bad.write_bytes(good.read_bytes())
    with h5py.File(bad, "r+") as f:
        f["PartType0/Densities"][5] = np.nan
    with pytest.raises(SceneError, match=r"/PartType0/Densities holds a non-finite value \(row 5\)"):
        read_snapshot(bad)


# ---------------------------------------------------------------- finished runs can be continued


def same_outputs(a, b, drop=()):
    """The outputs of two run folders hold the same bits: frames, diagnostics and summary (as
    files_of), snapshots by their datasets and header time (their attributes carry the scene,
    whose t_end differs between a continued run's early snapshots and a direct run's)."""
    fa, fb = files_of(a), files_of(b)
    for files in (fa, fb):
        for rel in [r for r in files if r.startswith("snapshots/") or r == "scene.yaml"]:
            files.pop(rel)
        if "summary.json" in files:
            s = json.loads(files["summary.json"])
            for key in drop:
                s.pop(key, None)
            files["summary.json"] = json.dumps(s, sort_keys=True).encode()
    assert fa == fb
    snaps_a, snaps_b = (sorted((Path(d) / "snapshots").glob("*.hdf5")) for d in (a, b))
    assert [p.name for p in snaps_a] == [p.name for p in snaps_b] and snaps_a
    for pa, pb in zip(snaps_a, snaps_b):
        with h5py.File(pa) as ha, h5py.File(pb) as hb:
            assert ha["Header"].attrs["Time"] == hb["Header"].attrs["Time"]
            names = sorted(ha["PartType0"])
            assert names == sorted(hb["PartType0"])
            for name in names:
                np.testing.assert_array_equal(
                    ha["PartType0"][name][...], hb["PartType0"][name][...], err_msg=f"{pa.name} {name}"
                )


@pytest.mark.parametrize("method", ["rk45", "leapfrog"])
def test_finished_run_continues_bitwise_like_one_longer_run(method, reference, tmp_path):
    """A run to t = 0.03 leaves a checkpoint of its final state; resumed with t_end = 0.05 it
    ends with the outputs of the run made straight to 0.05, bit for bit."""
    out = tmp_path / "run"
    first = warpsph.run(scene(**{"integrator.method": method, "time.t_end": 0.03}), out_dir=out)
    final = out / first.summary["checkpoint"]
    assert final.parent.name == "checkpoints" and ck.read_checkpoint(final).step == first.summary["steps"]
    assert ck.read_checkpoint(final).time == pytest.approx(0.03)
    result = warpsph.resume(out, overrides={"time.t_end": 0.05})
    assert result.summary["status"] == "completed" and result.summary["resumed_from"] == str(final)
    same_outputs(out, reference[method])
    assert len(list((out / "checkpoints").glob("*.hdf5"))) <= scene()["checkpoints"]["keep"]


def test_run_ending_between_outputs_continues_without_losing_one(tmp_path):
    """t_end = 0.025 is no output time (outputs every 0.01): the continued run still writes the
    outputs at 0.03, 0.04 and 0.05 after the extra one at 0.025."""
    out = tmp_path / "run"
    warpsph.run(scene(**{"time.t_end": 0.025}), out_dir=out)
    warpsph.resume(out, overrides={"time.t_end": 0.05})
    times = [row["time"] for row in warpsph.load_results(out)["diagnostics"]]
    assert times == pytest.approx([0.0, 0.01, 0.02, 0.025, 0.03, 0.04, 0.05])


def test_individual_time_steps_continue_bitwise(tmp_path):
    """The planet with individual time steps (bins, the block's state in the checkpoint): to
    250 s, continued to 500 s, equals the run straight to 500 s."""
    steps = {"integrator.timesteps": "individual", "integrator.time_bins": 2, "integrator.hydro_kicks": "particle"}
    planet = {"time.output_interval": 250.0, "output.vtk": False, **steps}
    direct, out = tmp_path / "direct", tmp_path / "run"
    warpsph.run(warpsph.load_scene(SCENES / "planet.yaml", {**planet, "time.t_end": 500.0}), out_dir=direct)
    warpsph.run(warpsph.load_scene(SCENES / "planet.yaml", {**planet, "time.t_end": 250.0}), out_dir=out)
    warpsph.resume(out, overrides={"time.t_end": 500.0})
    # counters of this process's work only (a resumed process counts from its resume)
    same_outputs(out, direct, drop=("substeps", "force_evaluations_per_particle", "gravity_evaluations_per_particle"))


def test_resume_of_a_completed_run_without_a_later_t_end_changes_nothing(reference, tmp_path, capsys):
    from warpsph import cli

    out = tmp_path / "run"
    warpsph.run(scene(**{"time.t_end": 0.02}), out_dir=out)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    code = cli.main(["--resume", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "the run is complete" in err and f"--resume {out} --set time.t_end=" in err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
