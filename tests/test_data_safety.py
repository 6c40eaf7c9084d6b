"""warpsph removes only what it wrote, and writes nothing through a symbolic link.

A run folder carries a marker (.warpsph-run); --overwrite removes only regular files of the exact
names warpsph writes there (warpsph/io/run_folder.py), resume and checkpoint pruning only theirs;
an unmarked non-empty folder is refused (exit 2, one line); a link where warpsph would write is
refused (exit 2, one line naming it). The same for studies and render. Each test plants decoy
files (under every folder name warpsph uses) and asserts their bytes afterwards.
"""

import hashlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, SCENES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import warpsph
from warpsph import cli
from warpsph.io import run_folder
from warpsph.io.checkpoint import Checkpoint, write_checkpoint
from warpsph.io.run_folder import MARKER, RUN_LAYOUT, remove_outputs, write_marker

SOD = SCENES / "sod.yaml"
TINY = [
    "--set",
    "time.t_end=0.02",
    "--set",
    "time.output_interval=0.01",
    "--set",
    "initial.particles=60",
    "--set",
    "hydro.smoothing.length=0.04",
    "--set",
    "integrator.method=leapfrog",
]
SUBFOLDERS = ("frames", "snapshots", "checkpoints", "stills", "maps")


def run_cli(capsys, *args):
    code = cli.main([str(a) for a in args])
    return code, capsys.readouterr().err


def tree(folder: Path) -> dict:
    """Every entry below ``folder`` (links not followed): kind and content hash, by relative path."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = Path(root) / name
            rel = str(path.relative_to(folder))
            if path.is_symlink():
                out[rel] = ("link", os.readlink(path))
            elif path.is_dir():
                out[rel] = ("dir",)
            else:
                out[rel] = ("file", hashlib.sha256(path.read_bytes()).hexdigest())
    return out


def one_line_error(code, err, *expected):
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("warpsph: error: ") and "Traceback" not in err, err
    for text in expected:
        assert text in err, err


def plant(folder: Path, names: list[str]) -> dict:
    """Decoy files (relative names) with distinct contents; returns name -> bytes."""
    planted = {}
    for rel in names:
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        planted[rel] = f"decoy {rel}".encode()
        path.write_bytes(planted[rel])
    return planted


def assert_kept(folder: Path, planted: dict) -> None:
    for rel, data in planted.items():
        assert (folder / rel).read_bytes() == data, rel


@pytest.fixture(scope="module")
def other_run(tmp_path_factory):
    """A finished run that links elsewhere point at; its bytes must never change."""
    out = tmp_path_factory.mktemp("other") / "run"
    assert cli.main([str(SOD), "--out", str(out), "--quiet", *TINY, "--set", "checkpoints.interval=0.01"]) == 0
    for sub in ("stills", "maps"):  # render's folders, as a rendered run has them
        plant(out, [f"{sub}/{'still_00000.png' if sub == 'stills' else 'map_00000.hdf5'}"])
    return out


# --------------------------------------------------------------------------- unmarked folders

#: a user's folder: their own scene.yaml, a thesis with a checkpoints/ folder, warpsph-like names
USER_FILES = [
    "scene.yaml",
    "table.md",
    "notes.txt",
    ".notes.tmp",
    "checkpoints/thesis.tex",
    "snapshots/snapshot_00000.hdf5",
    "frames/frame_00000.vtp",
    "stills/still_00000.png",
    "a/b/c/.deep.x1234567.tmp",
    "a/.scene.yaml.abcdefgh.tmp",
    "summary.json",
]


@pytest.mark.parametrize("overwrite", [False, True])
def test_an_unmarked_folder_is_refused_and_untouched(tmp_path, capsys, overwrite):
    out = tmp_path / "thesis"
    plant(out, USER_FILES)
    before = tree(out)
    code, err = run_cli(capsys, SOD, "--out", out, "--quiet", *TINY, *(["--overwrite"] if overwrite else []))
    one_line_error(code, err, str(out), "not a warpsph run folder", "choose another --out")
    assert tree(out) == before


def test_overwrite_never_walks_an_unmarked_folder(tmp_path, capsys, monkeypatch):
    """`--out ~ --overwrite`: the folder's top level is listed, nothing below it is."""
    home = tmp_path / "home"
    plant(home, [".bashrc", "projects/a/b/.x.tmp", "checkpoints/keep.txt"])
    listed = []
    real_listdir, real_scandir = os.listdir, os.scandir
    monkeypatch.setattr(os, "listdir", lambda p=".": listed.append(str(p)) or real_listdir(p))
    monkeypatch.setattr(os, "scandir", lambda p=".": listed.append(str(p)) or real_scandir(p))
    monkeypatch.setattr(os, "walk", lambda *a, **k: pytest.fail("os.walk over an unmarked folder"))
    monkeypatch.setattr(Path, "rglob", lambda *a, **k: pytest.fail("rglob over an unmarked folder"))
    code, err = run_cli(capsys, SOD, "--out", home, "--quiet", "--overwrite", *TINY)
    one_line_error(code, err, str(home))
    assert not [p for p in listed if p.startswith(str(home)) and p != str(home)], listed
    monkeypatch.undo()
    assert sorted(tree(home)) == [
        ".bashrc",
        "checkpoints",
        "checkpoints/keep.txt",
        "projects",
        "projects/a",
        "projects/a/b",
        "projects/a/b/.x.tmp",
    ]


def test_unmarked_folder_refused_in_a_real_process(tmp_path):
    out = tmp_path / "mine"
    plant(out, ["scene.yaml", "frames/notes.txt"])
    before = tree(out)
    cmd = [sys.executable, "-m", "warpsph", str(SOD), "--out", str(out), "--quiet", "--overwrite", *TINY]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300, check=False)
    err = "\n".join(ln for ln in proc.stderr.splitlines() if "CUDA" not in ln) + "\n"
    one_line_error(proc.returncode, err, str(out), "not a warpsph run folder")
    assert tree(out) == before


# --------------------------------------------------------------------------- marked run folders

#: files warpsph did not write, under every folder name it uses, with names close to its own
DECOYS = [
    "notes.txt",
    ".notes.tmp",
    "scene.yaml.bak",
    "summary.json.old",
    ".summary.json.abc.tmp",
    ".summary.json.ABCDEFGH.tmp",
    "snapshot_00000.hdf5",
    "movie.avi",
    "my_movie.mp4",
    "frames/notes.txt",
    "frames/frame_1.vtp",
    "frames/frame_000001.vtp",
    "frames/frame_00000.vtp.bak",
    "frames/.frame_00000.vtp.tmp",
    "frames/snapshot_00000.hdf5",
    "snapshots/snapshot_1.hdf5",
    "snapshots/snapshot_00000.h5",
    "snapshots/old/snapshot_00000.hdf5",
    "checkpoints/thesis.tex",
    "checkpoints/checkpoint_1.hdf5",
    "checkpoints/checkpoint_00000001.hdf5",
    "stills/notes.png",
    "stills/still_0.png",
    "stills/still_00000_moment.png",
    "maps/map_1.hdf5",
    "maps/readme.txt",
]
#: stale files of warpsph's own names, from an earlier run and its render
STALE = [
    "movie.mp4",
    "profiles.png",
    ".movie.partial.mp4",
    ".diagnostics.csv.a1b2c3d4.tmp",
    "stills/still_00001.png",
    "stills/still_00002_contact.png",
    "maps/map_00000.hdf5",
    "checkpoints/checkpoint_000000005.hdf5",
    "frames/frame_00007.vtp",
    "frames/.frame_00009.vtp.abcd_123.tmp",
]


def test_overwrite_replaces_warpsph_outputs_and_keeps_the_rest(tmp_path, capsys):
    out = tmp_path / "run"
    assert run_cli(capsys, SOD, "--out", out, "--quiet", *TINY)[0] == 0
    old_frame = (out / "frames" / "frame_00000.vtp").stat().st_ino
    planted = plant(out, DECOYS)
    plant(out, STALE)
    code, err = run_cli(capsys, SOD, "--out", out, "--quiet", "--overwrite", *TINY, "--set", "initial.particles=80")
    assert code == 0, err
    assert_kept(out, planted)
    for rel in STALE:
        assert not (out / rel).exists(), rel
    assert (out / "frames" / "frame_00000.vtp").stat().st_ino != old_frame  # written again
    assert json.loads((out / "summary.json").read_text())["particles"] == 80
    assert json.loads((out / MARKER).read_text())["kind"] == "run"


def test_overwrite_removes_emptied_subfolders_only(tmp_path, capsys):
    out = tmp_path / "run"
    assert run_cli(capsys, SOD, "--out", out, "--quiet", *TINY)[0] == 0
    plant(out, ["stills/still_00000.png", "maps/map_00000.hdf5", "maps/mine.txt"])
    assert run_cli(capsys, SOD, "--out", out, "--quiet", "--overwrite", *TINY)[0] == 0
    assert not (out / "stills").exists()
    assert sorted(p.name for p in (out / "maps").iterdir()) == ["mine.txt"]


def test_every_file_a_run_writes_is_one_of_its_names(tmp_path):
    """The layout is complete: everything a run (with checkpoints) leaves is removable by name."""
    out = tmp_path / "run"
    scene = warpsph.load_scene(
        SOD,
        {
            "time.t_end": 0.02,
            "time.output_interval": 0.01,
            "initial.particles": 60,
            "hydro.smoothing.length": 0.04,
            "integrator.method": "leapfrog",
            "checkpoints.interval": 0.005,
            "checkpoints.keep": 10,
        },
    )
    warpsph.run(scene, out_dir=out)
    files = [p for p in out.rglob("*") if p.is_file()]
    assert {p.parent.name for p in files} >= {"run", "frames", "snapshots", "checkpoints"}
    foreign = []
    for p in files:
        folder = None if p.parent == out else p.parent.name
        if p.name not in (MARKER, ".lock") and not RUN_LAYOUT.names(folder).fullmatch(p.name):
            foreign.append(p)
    assert not foreign
    remove_outputs(out, RUN_LAYOUT)
    assert sorted(p.name for p in out.iterdir()) == [".lock", MARKER]


def test_render_and_study_names_are_in_the_layout():
    from render.map_files import map_path
    from render.map_movie import MOMENT_LABELS
    from render.movie import partial_path

    root = Path("OUT")
    names = [map_path(root, 0), map_path(root, 123456)]
    names += [partial_path(root / "movie.mp4"), partial_path(root / "movie.gif")]
    names += [root / "stills" / f"still_{7:05d}_{m}.png" for m in MOMENT_LABELS]
    for path in names:
        folder = None if path.parent == root else path.parent.name
        assert RUN_LAYOUT.names(folder).fullmatch(path.name), path
    assert run_folder.POINT_FOLDER.fullmatch(f"{7:03d}") and run_folder.POINT_FOLDER.fullmatch(f"{1234:03d}")


def _oracle(folder: str | None, name: str) -> bool:
    """Whether warpsph writes ``name`` in ``folder``: its formats, stated independently of the
    layout's patterns."""
    top = [
        "frames.pvd",
        "summary.json",
        "diagnostics.csv",
        "diagnostics.png",
        "scene.yaml",
        "movie.mp4",
        "movie.gif",
        "profiles.png",
    ]
    numbered = {
        "frames": ("frame_", 5, ".vtp"),
        "snapshots": ("snapshot_", 5, ".hdf5"),
        "checkpoints": ("checkpoint_", 9, ".hdf5"),
        "maps": ("map_", 5, ".hdf5"),
        "stills": ("still_", 5, ".png"),
    }

    def own(n):
        if folder is None:
            return n in top
        prefix, width, suffix = numbered[folder]
        if folder == "stills":
            for moment in ("_contact", "_max_separation", "_end"):
                if n.endswith(moment + suffix):
                    n = n[: -len(moment + suffix)] + suffix
        digits = n[len(prefix) : -len(suffix)] if n.startswith(prefix) and n.endswith(suffix) else ""
        return digits.isdigit() and digits.isascii() and n == f"{prefix}{int(digits):0{width}d}{suffix}"

    if folder is None and name in (".movie.partial.mp4", ".movie.partial.gif"):
        return True
    parts = name.split(".")
    if name.startswith(".") and name.endswith(".tmp") and len(parts) >= 4:
        random = parts[-2]
        if len(random) == 8 and all(c in "abcdefghijklmnopqrstuvwxyz0123456789_" for c in random):
            return own(".".join(parts[1:-2]))
    return own(name)


def _near(name: str):
    """Names one edit away from ``name`` (and the name itself)."""
    chars = st.sampled_from("a_0.9Xt")
    return st.one_of(
        st.just(name),
        st.integers(0, len(name) - 1).map(lambda i: name[:i] + name[i + 1 :]),  # a character less
        st.tuples(st.integers(0, len(name)), chars).map(lambda t: name[: t[0]] + t[1] + name[t[0] :]),  # one more
        # one character other
        st.tuples(st.integers(0, len(name) - 1), chars).map(lambda t: name[: t[0]] + t[1] + name[t[0] + 1 :]),
    )


SEEDS = {
    None: ["summary.json", "movie.mp4", ".scene.yaml.abcdefgh.tmp", ".movie.partial.gif"],
    "frames": ["frame_00012.vtp", ".frame_00003.vtp.k2j4h5g6.tmp"],
    "snapshots": ["snapshot_00000.hdf5"],
    "checkpoints": ["checkpoint_000000120.hdf5"],
    "stills": ["still_00004_contact.png"],
    "maps": ["map_00031.hdf5"],
}
NAMES = st.sampled_from(list(SEEDS)).flatmap(lambda f: st.tuples(st.just(f), st.sampled_from(SEEDS[f]).flatmap(_near)))


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(NAMES, min_size=1, max_size=12))
def test_overwrite_removes_exactly_warpsph_names(tmp_path_factory, entries):
    """Names near warpsph's own, in every folder: removed exactly when warpsph writes that name."""
    out = tmp_path_factory.mktemp("near")
    write_marker(out, "run")
    planted = {}
    for folder, name in entries:
        if name in ("", ".", "..") or "/" in name:
            continue
        rel = name if folder is None else f"{folder}/{name}"
        if rel not in planted and name not in (MARKER, ".lock"):
            planted.update(plant(out, [rel]))
    remove_outputs(out, RUN_LAYOUT)
    for rel, data in planted.items():
        folder, _, name = rel.rpartition("/")
        expected_gone = _oracle(folder or None, name)
        assert (out / rel).exists() != expected_gone, rel
        if not expected_gone:
            assert (out / rel).read_bytes() == data


def test_a_study_marked_folder_is_not_a_run_folder(tmp_path, capsys):
    out = tmp_path / "s"
    out.mkdir()
    write_marker(out, "study")
    plant(out, ["table.md"])
    code, err = run_cli(capsys, SOD, "--out", out, "--quiet", "--overwrite", *TINY)
    one_line_error(code, err, "is a warpsph study folder")
    assert (out / "table.md").exists()


def test_a_damaged_marker_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    plant(out, ["notes.txt"])
    (out / MARKER).write_text('{"format": "something else"}')
    code, err = run_cli(capsys, SOD, "--out", out, "--quiet", "--overwrite", *TINY)
    one_line_error(code, err, MARKER, "not a warpsph folder marker")
    assert (out / "notes.txt").exists()


# --------------------------------------------------------------------------- links


def fresh_run(tmp_path, capsys, name="run") -> Path:
    out = tmp_path / name
    assert run_cli(capsys, SOD, "--out", out, "--quiet", *TINY)[0] == 0
    return out


@pytest.mark.parametrize("sub", SUBFOLDERS)
def test_overwrite_refuses_a_linked_subfolder(tmp_path, capsys, other_run, sub):
    """The case seen: frames/ linked to another run's folder; that run's files never change."""
    out = fresh_run(tmp_path, capsys)
    import shutil

    shutil.rmtree(out / sub, ignore_errors=True)
    (out / sub).symlink_to(other_run / sub)
    before, mine = tree(other_run), tree(out)
    code, err = run_cli(capsys, SOD, "--out", out, "--quiet", "--overwrite", *TINY)
    one_line_error(code, err, str(out / sub), "symbolic link")
    assert tree(other_run) == before and tree(out) == mine


@pytest.mark.parametrize(
    "rel",
    [
        "scene.yaml",
        "summary.json",
        "frames.pvd",
        ".lock",
        "snapshots/snapshot_00001.hdf5",
        "frames/frame_00000.vtp",
        "checkpoints/checkpoint_000000000.hdf5",
    ],
)
def test_overwrite_refuses_a_linked_file(tmp_path, capsys, other_run, rel):
    out = fresh_run(tmp_path, capsys)
    target = other_run / rel if (other_run / rel).exists() else other_run / "summary.json"
    (out / rel).parent.mkdir(exist_ok=True)
    (out / rel).unlink(missing_ok=True)
    (out / rel).symlink_to(target)
    before = tree(other_run)
    code, err = run_cli(capsys, SOD, "--out", out, "--quiet", "--overwrite", *TINY)
    one_line_error(code, err, str(out / rel), "symbolic link")
    assert tree(other_run) == before and (out / rel).is_symlink()


@pytest.mark.parametrize("resume", [False, True])
def test_out_folder_that_is_a_link_is_refused(tmp_path, capsys, other_run, resume):
    link = tmp_path / "link"
    if resume:
        link.symlink_to(other_run)
        before = tree(other_run)
        code, err = run_cli(capsys, "--resume", link, "--quiet", "--set", "time.t_end=0.03")
        one_line_error(code, err, str(link), "symbolic link", str(other_run))
        assert tree(other_run) == before
    else:
        empty = tmp_path / "empty"
        empty.mkdir()
        link.symlink_to(empty)
        code, err = run_cli(capsys, SOD, "--out", link, "--quiet", *TINY)
        one_line_error(code, err, str(link), "symbolic link")
        assert list(empty.iterdir()) == []


# --------------------------------------------------------------------------- resume and pruning


@pytest.fixture
def interrupted(tmp_path):
    """A run stopped after its 3rd step, with a checkpoint (leapfrog, 60 particles)."""
    out = tmp_path / "run"
    polls = {"n": 0}

    def stop():
        polls["n"] += 1
        return "SIGINT" if polls["n"] == 3 else None

    scene = warpsph.load_scene(
        SOD,
        {
            "time.t_end": 0.02,
            "time.output_interval": 0.005,
            "initial.particles": 60,
            "hydro.smoothing.length": 0.04,
            "integrator.method": "leapfrog",
            "checkpoints.interval": 0.005,
        },
    )
    with pytest.raises(warpsph.Interrupted):
        warpsph.run(scene, out_dir=out, should_stop=stop)
    return out


def test_resume_removes_only_its_own_later_outputs(interrupted):
    decoys = [
        "frames/frame_9.vtp",
        "frames/frame_00099.vtp.bak",
        "frames/.notes.tmp",
        "snapshots/notes.txt",
        "snapshots/snapshot_000099.hdf5",
        "checkpoints/thesis.tex",
        ".summary.json.tmp",
        "summary.json.bak",
    ]
    planted = plant(interrupted, decoys)
    later = plant(
        interrupted, ["frames/frame_00099.vtp", "snapshots/snapshot_00099.hdf5", "frames/.frame_00001.vtp.zzzzzzzz.tmp"]
    )
    result = warpsph.resume(interrupted)
    assert result.summary["status"] == "completed"
    assert_kept(interrupted, planted)
    for rel in later:
        assert not (interrupted / rel).exists(), rel


def test_resume_removes_the_render_outputs_of_the_run_before_it(interrupted):
    """The movie, stills, maps and figure of a run show it before its checkpoint: a resume removes
    them (the run's render step draws them again from every frame, and would otherwise refuse to
    replace them); a user's files beside them stay."""
    planted = plant(interrupted, ["stills/mine.png", "maps/notes.txt", "movie.mp4.bak", "my_movie.mp4"])
    stale = plant(
        interrupted,
        ["movie.mp4", "profiles.png", "stills/still_00003_end.png", "maps/map_00001.hdf5", ".movie.partial.mp4"],
    )
    assert warpsph.resume(interrupted).summary["status"] == "completed"
    assert_kept(interrupted, planted)
    for rel in stale:
        assert not (interrupted / rel).exists(), rel


@pytest.mark.parametrize("sub", ["snapshots", "frames", "checkpoints"])
def test_resume_refuses_a_linked_subfolder(interrupted, capsys, other_run, sub):
    import shutil

    if sub == "checkpoints":  # the checkpoint read through the link would be another run's
        shutil.copytree(interrupted / sub, interrupted.parent / "ckpts")
        shutil.rmtree(interrupted / sub)
        (interrupted / sub).symlink_to(interrupted.parent / "ckpts")
    else:
        shutil.rmtree(interrupted / sub)
        (interrupted / sub).symlink_to(other_run / sub)
    before, mine = tree(other_run), tree(interrupted)
    code, err = run_cli(capsys, "--resume", interrupted, "--quiet")
    one_line_error(code, err, str(interrupted / sub), "symbolic link")
    assert tree(other_run) == before and tree(interrupted) == mine


def test_an_old_unmarked_run_folder_resumes_and_is_marked(interrupted, capsys):
    (interrupted / MARKER).unlink()
    assert run_cli(capsys, "--resume", interrupted, "--quiet")[0] == 0
    assert json.loads((interrupted / MARKER).read_text())["kind"] == "run"


def _checkpoint(step: int) -> Checkpoint:
    n = 4
    return Checkpoint(
        scene_yaml="x",
        time=0.0,
        step=step,
        dt_next=1.0,
        next_output=0,
        output_index=0,
        integrator="leapfrog",
        evaluations=0,
        rejected_steps=0,
        grid_dims=(1, 1, 1),
        grid_cell=1.0,
        elapsed_stepping_s=0.0,
        records=[],
        Y=np.zeros((n, 7)),
        F=np.zeros((n, 7)),
        smoothing_length=np.ones(n),
        masses=np.ones(n),
        particle_id=np.arange(n),
        body=None,
    )


def test_checkpoint_pruning_removes_only_checkpoints(tmp_path):
    folder = tmp_path / "checkpoints"
    elsewhere = tmp_path / "elsewhere.hdf5"
    elsewhere.write_bytes(b"someone's file")
    planted = plant(
        tmp_path,
        [
            "checkpoints/thesis.tex",
            "checkpoints/checkpoint_1.hdf5",
            "checkpoints/checkpoint_0000000001.hdf5",
            "checkpoints/.checkpoint_000000001.hdf5.tmp",
        ],
    )
    (folder / "checkpoint_000000000.hdf5").symlink_to(elsewhere)
    (folder / "checkpoint_000000003.hdf5").mkdir()
    for step in (5, 10, 1000, 7):
        write_checkpoint(folder, _checkpoint(step), keep=2)
    assert_kept(tmp_path, planted)
    assert elsewhere.read_bytes() == b"someone's file" and (folder / "checkpoint_000000000.hdf5").is_symlink()
    assert (folder / "checkpoint_000000003.hdf5").is_dir()
    real = sorted(p.name for p in folder.glob("checkpoint_?????????.hdf5") if p.is_file() and not p.is_symlink())
    # the highest steps, and never the one just written (a resume from an older checkpoint)
    assert real == ["checkpoint_000000007.hdf5", "checkpoint_000001000.hdf5"]


def test_stale_temporaries_only_in_a_marked_folder(tmp_path):
    from warpsph.io.run_folder import remove_stale_temporaries

    names = [".scene.yaml.abcdefgh.tmp", "frames/.frame_00000.vtp.abcdefgh.tmp", "a/.scene.yaml.abcdefgh.tmp"]
    plant(tmp_path, names)
    assert remove_stale_temporaries(tmp_path) == []  # unmarked: nothing
    write_marker(tmp_path, "run")
    removed = remove_stale_temporaries(tmp_path)
    assert sorted(str(p.relative_to(tmp_path)) for p in removed) == sorted(names[:2])
    assert (tmp_path / names[2]).exists()  # a/ is no warpsph folder


# --------------------------------------------------------------------------- studies

QUICK_STUDY = """scene: {scene}
base: {{time.t_end: 0.01, time.output_interval: 0.01, integrator.method: leapfrog, initial.particles: 60,
        hydro.smoothing.length: 0.04}}
"""


def study_file(tmp_path) -> Path:
    path = tmp_path / "study.yaml"
    path.write_text(QUICK_STUDY.format(scene=SOD))
    return path


@pytest.mark.parametrize("overwrite", [False, True])
def test_an_unmarked_study_folder_is_refused_and_untouched(tmp_path, capsys, overwrite):
    out = tmp_path / "studies"
    plant(out, ["table.md", "points.csv", "points/notes.txt", "points/000/summary.json", "study.yaml"])
    before = tree(out)
    code, err = run_cli(capsys, "study", study_file(tmp_path), "--out", out, *(["--overwrite"] if overwrite else []))
    one_line_error(code, err, str(out), "not a warpsph study folder")
    assert tree(out) == before


def test_study_overwrite_keeps_what_the_study_did_not_write(tmp_path, capsys):
    path, out = study_file(tmp_path), tmp_path / "study"
    assert run_cli(capsys, "study", path, "--out", out)[0] == 0
    planted = plant(
        out,
        [
            "notes.md",
            "table.md.bak",
            "points/notes.txt",
            "points/01/summary.json",
            "points/000/mine.txt",
            "points/000/frames/notes.txt",
            "points/0000/point.json",
        ],
    )
    old_table = (out / "table.md").stat().st_ino
    code, err = run_cli(capsys, "study", path, "--out", out, "--overwrite")
    assert code == 0, err
    assert_kept(out, planted)
    assert (out / "table.md").stat().st_ino != old_table
    assert json.loads((out / "points" / "000" / "point.json").read_text())["status"] == "completed"


def test_study_overwrite_refuses_linked_points(tmp_path, capsys, other_run):
    path, out = study_file(tmp_path), tmp_path / "study"
    assert run_cli(capsys, "study", path, "--out", out)[0] == 0
    import shutil

    shutil.rmtree(out / "points" / "000")
    (out / "points" / "000").symlink_to(other_run)
    before = tree(other_run)
    code, err = run_cli(capsys, "study", path, "--out", out, "--overwrite")
    one_line_error(code, err, str(out / "points" / "000"), "symbolic link")
    assert tree(other_run) == before


# --------------------------------------------------------------------------- render


def test_render_refuses_links_on_the_way(tmp_path):
    from render.errors import RenderError
    from render.targets import check_targets

    run, elsewhere = tmp_path / "run", tmp_path / "elsewhere"
    plant(elsewhere, ["still_00000.png", "map_00000.hdf5", "movie.mp4"])
    run.mkdir()
    (run / "stills").symlink_to(elsewhere)
    with pytest.raises(RenderError, match=re.escape(str(run / "stills")) + ".*symbolic link"):
        check_targets(run, [run / "stills" / "still_00000.png"], overwrite=True)
    (run / "movie.mp4").symlink_to(elsewhere / "movie.mp4")
    with pytest.raises(RenderError, match="symbolic link"):
        check_targets(run, [run / "movie.mp4"], overwrite=True)
    (run / "movie.mp4").unlink()
    (run / ".movie.partial.mp4").symlink_to(elsewhere / "movie.mp4")
    with pytest.raises(RenderError, match=re.escape(".movie.partial.mp4")):
        check_targets(run, [run / "movie.mp4"], overwrite=True, partial=[run / ".movie.partial.mp4"])
    link = tmp_path / "link"
    link.symlink_to(run)
    with pytest.raises(RenderError, match="the run folder is a symbolic link"):
        check_targets(link, [link / "profiles.png"], overwrite=True)
    check_targets(run, [run / "maps" / "map_00000.hdf5", tmp_path / "mine" / "movie.mp4"], overwrite=False)
    assert sorted(tree(elsewhere)) == ["map_00000.hdf5", "movie.mp4", "still_00000.png"]


def test_render_overwrite_refuses_a_linked_figure(tmp_path, capsys, other_run):
    """A 1-D run's profile figure (python -m render OUT --overwrite) linked to another file."""
    from render.cli import main as render_main

    out = fresh_run(tmp_path, capsys)
    theirs = other_run / "summary.json"
    before = theirs.read_bytes()
    (out / "profiles.png").symlink_to(theirs)
    assert render_main([str(out), "--overwrite", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "profiles.png" in err and "symbolic link" in err
    assert theirs.read_bytes() == before
    (out / "profiles.png").unlink()
    assert render_main([str(out), "--no-progress"]) == 0
    assert (out / "profiles.png").is_file() and not (out / "profiles.png").is_symlink()
