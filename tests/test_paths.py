"""Paths the operating system refuses, outputs of the renderer that cannot be written, and
Warp's kernel cache when it is unusable or damaged: one line (or one notice), never a traceback."""

import contextlib
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, SCENES
from test_render import make_collision_output

from warpsph import cli

SOD = str(SCENES / "sod.yaml")
STUDY = str(SCENES / "studies" / "quick.yaml")


def too_long_component(tmp_path):
    return tmp_path / ("a" * 300) / "run"  # a name over NAME_MAX (255 bytes)


def too_long_in_all(tmp_path):
    return tmp_path.joinpath(*["b" * 200] * 22)  # over PATH_MAX (4096 bytes)


def under_a_file(tmp_path):
    (tmp_path / "file").write_text("a file, not a folder")
    return tmp_path / "file" / "run"


PATHS = [too_long_component, too_long_in_all, under_a_file]


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("make", PATHS, ids=lambda f: f.__name__)
def test_paths_the_system_refuses(make, tmp_path, capsys):
    """--out (exit 4: an output that cannot be written), --resume and python -m render OUT
    (exit 2: no run folder to read), study --out (exit 4): one line naming the path."""
    from render.cli import main as render_main

    path = make(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    checks = [
        (
            lambda: cli.main([SOD, "--out", str(path), "--quiet"]),
            4,
            "cannot",
        ),  # "cannot create" or "cannot examine" the output folder
        (lambda: cli.main(["--resume", str(path), "--quiet"]), 2, "run folder"),
        (lambda: render_main([str(path)]), 2, "output folder"),
        (lambda: cli.main(["study", STUDY, "--out", str(path)]), 4, "cannot"),
    ]
    for call, code, text in checks:
        got = call()
        err = capsys.readouterr().err
        assert got == code and one_line(err) and text in err and str(path)[:200] in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_a_folder_that_cannot_be_entered(tmp_path):
    """EACCES on stat (another user's folder; the tests run as root, so a forked child drops to
    nobody): --out exit 4, --resume and render exit 2, one line each."""
    if os.getuid() != 0:
        pytest.skip("needs root to drop privileges")
    import render.api  # noqa: F401
    import render.cli
    import render.output  # noqa: F401 - imported before the child loses access to the interpreter's files
    import warpsph.config.preflight  # noqa: F401
    import warpsph.io.lock  # noqa: F401
    import warpsph.io.outputs  # noqa: F401

    locked = tmp_path / "locked"
    (locked / "run").mkdir(parents=True)
    locked.chmod(0o700)
    os.chmod(tmp_path, 0o755)
    cases = [
        (cli.main, [SOD, "--out", str(locked / "run" / "new"), "--quiet"], 4, "Permission denied"),
        (cli.main, ["--resume", str(locked / "run"), "--quiet"], 2, "Permission denied"),
        (render.cli.main, [str(locked / "run")], 2, "Permission denied"),
    ]
    for main, argv, code, text in cases:
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: nobody, its stderr into the pipe
            try:
                os.close(read)
                os.dup2(write, 2)
                sys.stderr = os.fdopen(2, "w", closefd=False)
                os.setgid(65534)
                os.setuid(65534)
                got = main(argv)
                sys.stderr.flush()
            finally:
                os._exit(locals().get("got", 99))
        os.close(write)
        with os.fdopen(read) as f:
            err = f.read()
        status = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
        assert status == code and one_line(err) and text in err, (argv, status, err)
    assert sorted(p.name for p in (locked / "run").iterdir()) == []


# ------------------------------------------------------------------------------ render outputs


@pytest.fixture
def collision(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    return make_collision_output(out, n=100, frames=3)


@contextlib.contextmanager
def file_size_limit(size: int):
    """``ulimit -f`` for this process and the processes it starts (map writer, ffmpeg)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (size, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))


def render(capsys, *args):
    from render.cli import main

    code = main([*map(str, args), "--no-progress"])
    err = capsys.readouterr().err
    return code, [line for line in err.splitlines() if line.startswith("render: error")], err


def no_temporaries(folder: Path) -> bool:
    return not [p for p in folder.rglob("*") if p.name.startswith(".") and (p.suffix == ".tmp" or ".partial" in p.name)]


def test_maps_beyond_the_file_size_limit(collision, capsys):
    """ulimit -f: the first map over the limit is exit 4 naming it; no temporary is left."""
    with file_size_limit(8192):
        code, errors, err = render(capsys, collision, "--size", "256x256", "--maps", "--no-movie", "--no-stills")
    assert code == 4 and len(errors) == 1, err
    assert "cannot write" in errors[0] and "map_0000" in errors[0] and "File too large" in errors[0], err
    assert no_temporaries(collision)


def test_movie_beyond_the_file_size_limit_is_not_reported_as_written(collision, capsys):
    """ffmpeg is killed by SIGXFSZ mid-movie and imageio-ffmpeg does not say so: the frames are
    counted, exit 4, and no (truncated) movie is left under its name."""
    movie = collision / "movie.mp4"
    with file_size_limit(2048):
        code, errors, err = render(capsys, collision, "--size", "256x256", "--no-maps", "--no-stills", "--movie", movie)
    assert code == 4 and len(errors) == 1 and f"cannot write {movie}" in errors[0] and "File too large" in errors[0], (
        err
    )
    assert not movie.exists() and no_temporaries(collision)


def test_movie_paths_that_cannot_be_written(collision, tmp_path, capsys):
    for movie in (under_a_file(tmp_path).with_suffix(".mp4"), Path("/proc/movie.mp4")):
        code, errors, err = render(capsys, collision, "--size", "128x128", "--no-maps", "--no-stills", "--movie", movie)
        assert code == 4 and len(errors) == 1 and f"cannot write {movie}" in errors[0], err


# ------------------------------------------------------------------------------ Warp's kernel cache

KERNEL_SCRIPT = """
import sys
from warpsph import kernel_cache
kernel_cache.prepare()
import warp as wp
wp.config.log_level = wp.LOG_ERROR

@wp.kernel
def twice(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = 2.0 * a[i]

a = wp.array([1.0, 2.0, 3.0], dtype=float, device="cpu")
wp.launch(twice, dim=3, inputs=[a], device="cpu")
print(a.numpy().tolist())
kernel_cache.cleanup()
"""


def run_kernel(cache, cwd):
    """KERNEL_SCRIPT in a process of its own (Warp compiles from source files, so a file)."""
    script = Path(cwd) / "twice.py"
    script.write_text(KERNEL_SCRIPT)
    env = dict(os.environ, PYTHONPATH=str(ROOT), WARP_CACHE_PATH=str(cache))
    return subprocess.run([sys.executable, str(script)], cwd=cwd, capture_output=True, text=True, timeout=300, env=env)


@pytest.fixture(scope="module")
def tiny_cache(tmp_path_factory):
    """A kernel cache holding one small compiled module."""
    cache = tmp_path_factory.mktemp("kernels") / "cache"
    done = run_kernel(cache, cache.parent)
    assert done.returncode == 0 and "[2.0, 4.0, 6.0]" in done.stdout, done.stderr
    assert list(cache.rglob("*.o")) and list(cache.rglob("*.meta"))
    return cache


def damage(cache: Path, pattern: str, keep) -> None:
    for path in cache.rglob(pattern):
        data = path.read_bytes()
        path.write_bytes(data[: keep(len(data))])


def test_truncated_object_files_are_found_before_warp_loads_them(tiny_cache, tmp_path):
    """Every cut of an object file (to 0, 10, 100 bytes, half, all but one byte) is found; the
    whole file is not (what Warp's linker would otherwise report, with its own lines)."""
    from warpsph.kernel_cache import _truncated_object

    whole = next(tiny_cache.rglob("*.o"))
    assert _truncated_object(str(whole.parent)) is None
    data = whole.read_bytes()
    for size in (0, 10, 100, len(data) // 2, len(data) - 1):
        folder = tmp_path / str(size)
        folder.mkdir()
        (folder / whole.name).write_bytes(data[:size])
        assert _truncated_object(str(folder)) == str(folder / whole.name), size


@pytest.mark.parametrize(
    "pattern, keep",
    [("*.o", lambda n: n // 2), ("*.meta", lambda n: 5)],
    ids=["object-half", "meta-truncated"],
)
def test_damaged_kernel_cache_is_compiled_afresh(pattern, keep, tiny_cache, tmp_path):
    """One notice naming the damaged module to delete, the right result, exit 0; the damaged
    cache is left as it was (warpsph did not write it), the temporary folder removed."""
    cache = tmp_path / "cache"
    shutil.copytree(tiny_cache, cache)
    damage(cache, pattern, keep)
    before = {p: p.read_bytes() for p in cache.rglob("*") if p.is_file()}
    temporaries = set(Path(os.environ.get("TMPDIR", "/tmp")).glob("warpsph-kernels-*"))
    done = run_kernel(cache, tmp_path)
    assert done.returncode == 0 and "[2.0, 4.0, 6.0]" in done.stdout, done.stderr
    lines = done.stderr.strip().splitlines()
    notices = [line for line in lines if line.startswith("warpsph: notice:")]
    assert len(notices) == 1 and "damaged module" in notices[0] and "delete" in notices[0], done.stderr
    assert not [line for line in lines if "Failed" in line or "Traceback" in line], done.stderr
    assert {p: p.read_bytes() for p in cache.rglob("*") if p.is_file()} == before
    assert set(Path(os.environ.get("TMPDIR", "/tmp")).glob("warpsph-kernels-*")) == temporaries


def test_unusable_kernel_cache_folder(tmp_path):
    """WARP_CACHE_PATH a regular file (the same path as a folder under a file, or one not
    writable): one notice, the kernels compiled into a temporary folder, the file untouched."""
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    done = run_kernel(blocker, tmp_path)
    assert done.returncode == 0 and "[2.0, 4.0, 6.0]" in done.stdout, done.stderr
    notices = [line for line in done.stderr.splitlines() if line.startswith("warpsph: notice:")]
    assert len(notices) == 1 and "cannot be used" in notices[0] and str(blocker) in notices[0], done.stderr
    assert "Traceback" not in done.stderr and blocker.read_text() == "not a folder"
