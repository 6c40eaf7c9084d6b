"""Full disks and I/O errors: every write of a run fails in turn (fault injection at the one
commit point of atomic writes), and on a real, small tmpfs. Each fault must end the run with
exit 4 and one line naming the file and the last complete checkpoint, leave no temporary file,
keep every kept file readable, and let the run resume to the end once space is back."""

import errno
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, SCENES

import warpsph
from warpsph import cli
from warpsph.io import atomic
from warpsph.io import checkpoint as ck
from warpsph.io.snapshot import read_snapshot

# a tiny tube: 3 outputs and 2 checkpoints, about 20 atomic writes in all
SMALL = {
    "initial.particles": 60,
    "hydro.smoothing.length": 0.04,
    "time.t_end": 0.02,
    "time.output_interval": 0.01,
    "checkpoints.interval": 0.005,
    "integrator.method": "leapfrog",
}


def small_scene():
    return warpsph.load_scene(SCENES / "sod.yaml", SMALL)


class FullDisk:
    """Make the k-th atomic write (1-based) fail with ENOSPC after its data went to the
    temporary file; ``k = None`` counts the writes without failing."""

    def __init__(self, k):
        self.k, self.count = k, 0
        self.real = atomic._commit

    def __call__(self, tmp, path, **options):
        self.count += 1
        if self.count == self.k:
            raise OSError(errno.ENOSPC, "No space left on device")
        return self.real(tmp, path, **options)


def writes_of_a_run(tmp_path, monkeypatch):
    counter = FullDisk(None)
    monkeypatch.setattr(atomic, "_commit", counter)
    warpsph.run(small_scene(), out_dir=tmp_path / "count")
    monkeypatch.setattr(atomic, "_commit", counter.real)
    return counter.count


def test_enospc_at_every_write_of_a_run(tmp_path, monkeypatch, capsys):
    n_writes = writes_of_a_run(tmp_path, monkeypatch)
    assert n_writes >= 15
    reference = json.loads((tmp_path / "count" / "summary.json").read_text())
    for k in range(1, n_writes + 1):
        out = tmp_path / f"k{k}"
        monkeypatch.setattr(atomic, "_commit", FullDisk(k))
        code = cli.main(
            [
                str(SCENES / "sod.yaml"),
                *sum((["--set", f"{a}={b}"] for a, b in SMALL.items()), []),
                "--out",
                str(out),
                "--quiet",
            ]
        )
        monkeypatch.setattr(atomic, "_commit", FullDisk(None).real)
        captured = capsys.readouterr()
        assert code == 4, (k, captured.err)
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1 and "No space left on device" in lines[0] and "Traceback" not in captured.err, (
            k,
            captured.err,
        )
        assert f"cannot write {out}" in lines[0], (k, lines[0])  # names the file (inside the run folder)
        assert not list(out.rglob(atomic.TEMP_GLOB)), k  # the failed write left no temporary file
        for snap in out.glob("snapshots/*.hdf5"):
            read_snapshot(snap)  # every kept snapshot is complete
        for ckpt in out.glob("checkpoints/*.hdf5"):
            ck.read_checkpoint(ckpt)
        if "last complete checkpoint: " in lines[0]:
            named = lines[0].split("last complete checkpoint: ")[1]
            assert Path(named).is_file()
            # space is back: the run resumes from it and ends as the uninterrupted run
            summary = warpsph.resume(out).summary
            assert summary["steps"] == reference["steps"] and summary["t_end"] == reference["t_end"], k
        else:
            assert "no checkpoint" in lines[0]


def test_write_error_inside_the_file_removes_the_temporary(tmp_path, monkeypatch):
    """An error while the bytes are written (not at the rename) also leaves nothing behind, and
    the error names the target file."""
    target = tmp_path / "data.bin"
    real_write_all = atomic._write_all

    def half_write(fd, data):
        real_write_all(fd, data[: len(data) // 2])
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(atomic, "_write_all", half_write)
    with pytest.raises(OSError) as info:
        atomic.atomic_write_bytes(target, b"x" * 100)
    assert info.value.filename == str(target)
    assert list(tmp_path.iterdir()) == []

    # and the same through a writer that is given the temporary file's name (atomic_path)
    def half_write_text(self, text):
        with open(self, "w") as f:
            f.write(text[: len(text) // 2])
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(Path, "write_text", half_write_text)
    with pytest.raises(OSError) as info:
        atomic.atomic_write_text(target, "some text")
    assert info.value.filename == str(target)
    assert list(tmp_path.iterdir()) == []


def test_resume_removes_stale_temporaries(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(warpsph.errors.Interrupted):
        warpsph.run(small_scene(), out_dir=out, should_stop=lambda: "SIGINT")
    # mkstemp's names (io/atomic.py): .NAME. + 8 random characters + .tmp
    stale = [
        out / ".diagnostics.csv.abc123_x.tmp",
        out / "snapshots" / ".snapshot_00001.hdf5.xyz0w9qq.tmp",
        out / "checkpoints" / ".checkpoint_000000009.hdf5.q1234567.tmp",
    ]
    for path in stale:
        path.parent.mkdir(exist_ok=True)
        path.write_bytes(b"partial")
    warpsph.resume(out)
    assert not any(path.exists() for path in stale)


def _can_mount_tmpfs(target: Path) -> bool:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    return (
        subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(target)], capture_output=True).returncode
        == 0
    )


#: 12 outputs of 60 particles: the pre-flight estimate (200 bytes per particle and output, about
#: 160 KiB here) passes a 200 or 300 KiB disk, but the files take about 430 KiB (each HDF5 file
#: carries the whole scene as attributes), so the disk fills mid-run.
TMPFS_RUN = {**SMALL, "time.output_interval": 0.002}


def _run_on_tmpfs(mount, size_kib):
    subprocess.run(["mount", "-o", f"remount,size={size_kib}k", str(mount)], check=True)
    args = sum((["--set", f"{a}={b}"] for a, b in TMPFS_RUN.items()), [])
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "warpsph", str(SCENES / "sod.yaml"), *args, "--out", str(mount / "run"), "--quiet"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


@pytest.fixture
def tmpfs(tmp_path):
    mount = tmp_path / "mnt"
    mount.mkdir()
    if not _can_mount_tmpfs(mount):
        pytest.skip("mounting a tmpfs needs root")
    yield mount
    subprocess.run(["umount", str(mount)], capture_output=True)


@pytest.mark.parametrize("size_kib", [200, 300])
def test_real_full_tmpfs(size_kib, tmpfs):
    """A real full file system (root mounts a small tmpfs): exit 4, one line, no crash (no
    signal exit), no 'Exception ignored' from HDF5 destructors, no temporary files left."""
    proc = _run_on_tmpfs(tmpfs, size_kib)
    lines = [line for line in proc.stderr.splitlines() if "CUDA" not in line]
    assert proc.returncode == 4, proc.stderr
    assert len(lines) == 1 and "No space left on device" in lines[0] and "last complete snapshot" in lines[0], (
        proc.stderr
    )
    assert "Exception ignored" not in proc.stderr and "Traceback" not in proc.stderr
    assert not list((tmpfs / "run").rglob(atomic.TEMP_GLOB))
    for snap in (tmpfs / "run").glob("snapshots/*.hdf5"):
        read_snapshot(snap)


def test_tmpfs_too_small_is_refused_before_the_run(tmpfs):
    proc = _run_on_tmpfs(tmpfs, 64)
    assert proc.returncode == 2 and "MiB of disk" in proc.stderr and "time.output_interval" in proc.stderr, proc.stderr
    assert not (tmpfs / "run").exists()


def test_read_only_file_system_gives_exit_4(tmpfs):
    subprocess.run(["mount", "-o", "remount,size=64m,ro", str(tmpfs)], check=True)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "warpsph", str(SCENES / "sod.yaml"), "--out", str(tmpfs / "run"), "--quiet"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert (
        proc.returncode == 4
        and f"cannot create the output folder {tmpfs / 'run'}: Read-only file system" in proc.stderr
    ), proc.stderr
