"""Files read back are validated, not trusted: checkpoints (--resume), relaxed-planet cache
entries, snapshots used as initial bodies, lab planet files and the snapshots the renderer
reads. Each crafted file is built here with h5py and goes through the real entry point; a
refusal is exit 2 with exactly one stderr line naming the file and the dataset, and a refused
resume changes nothing in its folder (docs/robustness.md, "What is validated on read")."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import ROOT, SCENES

import warpsph
from warpsph.cli import main as warpsph_main
from warpsph.config.params import Params
from warpsph.errors import SceneError
from warpsph.initial.planet_files import MAX_FILE_BYTES, read_lab_planet

RESUME_ARGS = ["--quiet", "--set", "time.t_end=0.03"]
HUGE = 2**40  # rows of a declared dataset: 8 TiB of float64, a few hundred bytes of file


@pytest.fixture(scope="module")
def sod_run(tmp_path_factory):
    """A short 1-D run with three snapshots and one checkpoint: the final one (t = 0.02), the
    only one kept."""
    out = tmp_path_factory.mktemp("sod") / "run"
    scene = warpsph.load_scene(
        SCENES / "sod.yaml", {"time.t_end": 0.02, "time.output_interval": 0.01, "checkpoints.keep": 1}
    )
    warpsph.run(scene, out_dir=out)
    assert len(list((out / "checkpoints").glob("checkpoint_*.hdf5"))) == 1
    return out


def folder_state(folder: Path) -> dict:
    """Every path below ``folder`` with its bytes (folders as None)."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None) for p in sorted(folder.rglob("*"))}


def copy_run(sod_run, tmp_path) -> tuple[Path, Path]:
    out = tmp_path / "run"
    shutil.copytree(sod_run, out)
    return out, sorted((out / "checkpoints").glob("checkpoint_*.hdf5"))[-1]


def replace(group, name, **create):
    """Replace dataset ``name`` of ``group`` by a new one made with ``create_dataset(**create)``."""
    del group[name]
    group.create_dataset(name, **create)


def one_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.strip() and not line.startswith("Warp CUDA warning")]
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]


def refused_resume(out: Path, capsys, *names: str) -> str:
    """--resume OUT is refused: exit 2, one line naming each of ``names``, the folder unchanged."""
    before = folder_state(out)
    capsys.readouterr()
    code = warpsph_main(["--resume", str(out), *RESUME_ARGS])
    line = one_line(capsys.readouterr().err)
    assert code == 2, line
    for name in names:
        assert name in line, (name, line)
    assert folder_state(out) == before
    return line


# --------------------------------------------------------------------------- checkpoints

N = 400  # particles of the sod run


def _negative_masses(f):
    f["State/Masses"][3] = -1.0
    f["State/Masses"][7] = 0.0


CHECKPOINT_CASES = {
    # name: (mutation of the checkpoint opened r+, dataset or attribute named, words of the message)
    "negative masses": (_negative_masses, "/State/Masses", "2 values are not > 0 (masses must be positive)"),
    "masses as strings": (
        lambda f: replace(f["State"], "Masses", data=np.array([b"1.0"] * N)),
        "/State/Masses",
        "strings",
    ),
    "masses as objects": (
        lambda f: replace(f["State"], "Masses", data=["m"] * N, dtype=h5py.string_dtype()),
        "/State/Masses",
        "strings",
    ),
    "compound masses": (
        lambda f: replace(f["State"], "Masses", data=np.zeros(N, dtype=[("a", "f8"), ("b", "i4")])),
        "/State/Masses",
        "compound",
    ),
    "short h": (
        lambda f: replace(f["State"], "SmoothingLengths", data=np.ones(N - 1)),
        "/State/SmoothingLengths",
        "shape (399,)",
    ),
    "F of 6 columns": (lambda f: replace(f["State"], "F", data=np.zeros((N, 6))), "/State/F", "shape (400, 6)"),
    "Y transposed": (lambda f: replace(f["State"], "Y", data=f["State/Y"][...].T.copy()), "/State/Y", "shape (7, 400)"),
    "NaN in Y": (lambda f: f["State/Y"].__setitem__((5, 0), np.nan), "/State/Y", "non-finite"),
    "inf in F": (lambda f: f["State/F"].__setitem__((9, 3), np.inf), "/State/F", "non-finite"),
    "negative energy": (lambda f: f["State/Y"].__setitem__((2, 6), -1.0), "/State/Y", "negative"),
    "y in a 1-D run": (lambda f: f["State/Y"].__setitem__((2, 1), 0.5), "/State/Y", "unused in a 1-D run"),
    "float IDs": (
        lambda f: replace(f["State"], "ParticleIDs", data=np.arange(N, dtype=float)),
        "/State/ParticleIDs",
        "integer",
    ),
    "body 5": (
        lambda f: f["State"].create_dataset("BodyIDs", data=np.full(N, 5, dtype=np.int32)),
        "/State/BodyIDs",
        "0 and 1",
    ),
    "Extra NaN": (
        lambda f: f["State"].create_group("Extra").create_dataset("X", data=np.full(N, np.nan)),
        "/State/Extra/X",
        "non-finite",
    ),
    "Extra short": (
        lambda f: f["State"].create_group("Extra").create_dataset("X", data=np.ones(3)),
        "/State/Extra/X",
        "shape (3,)",
    ),
    "Y declared 2^40 rows": (
        lambda f: replace(
            f["State"], "Y", shape=(HUGE, 7), maxshape=(None, 7), chunks=(1024, 7), dtype="f8", compression="gzip"
        ),
        "/State/F",
        "shape (400, 7)",  # the particle count is Y's: the other arrays do not match it
    ),
    "everything declared 2^40 rows": (
        lambda f: [
            replace(
                f["State"],
                name,
                shape=(HUGE, 7) if name in "YF" else (HUGE,),
                chunks=(1024, 7) if name in "YF" else (1024,),
                dtype="i8" if name == "ParticleIDs" else "f8",
                compression="gzip",
            )
            for name in ("Y", "F", "SmoothingLengths", "Masses", "ParticleIDs")
        ],
        "/State/Y",
        "refused before reading",
    ),
    "no masses": (lambda f: f["State"].__delitem__("Masses"), "/State/Masses", "missing"),
    "negative step": (lambda f: f["Run"].attrs.__setitem__("step", np.int64(-3)), "/Run/@step", ">= 0"),
    "NaN time": (lambda f: f["Run"].attrs.__setitem__("time", np.nan), "/Run/@time", "not finite"),
    "step as string": (lambda f: f["Run"].attrs.__setitem__("step", "5"), "/Run/@step", "a string"),
    "zero dt": (lambda f: f["Run"].attrs.__setitem__("dt_next", 0.0), "/Run/@dt_next", "> 0"),
    "grid dims 0": (lambda f: f["Run"].attrs.__setitem__("grid_dims", np.array([0, 1, 1])), "/Run/@grid_dims", ">= 1"),
    "grid dims 2 values": (
        lambda f: f["Run"].attrs.__setitem__("grid_dims", np.array([77, 1])),
        "/Run/@grid_dims",
        "3 cell counts",
    ),
    "grid of 2^40 cells": (
        lambda f: f["Run"].attrs.__setitem__("grid_dims", np.array([2**20, 2**20, 1])),
        "/Run/@grid_dims",
        "cells for 400",
    ),
    "grid dims float": (
        lambda f: f["Run"].attrs.__setitem__("grid_dims", np.array([77.0, 1, 1])),
        "/Run/@grid_dims",
        "integer",
    ),
    "records nested": (
        lambda f: f["Run"].attrs.__setitem__("records", "[" * 100000 + "]" * 100000),
        "/Run/@records",
        "nested too deeply",
    ),
    "records not rows": (
        lambda f: f["Run"].attrs.__setitem__("records", json.dumps([[1, 2], {"a": 1}])),
        "/Run/@records",
        "list of {name: number}",
    ),
    "records NaN": (
        lambda f: f["Run"].attrs.__setitem__("records", '[{"time": NaN}, {"time": 1}]'),
        "/Run/@records",
        "finite number",
    ),
    "records one short": (
        lambda f: f["Run"].attrs.__setitem__("records", json.dumps(json.loads(f["Run"].attrs["records"])[:1])),
        "/Run/@records",
        "1 rows",
    ),
    "next output beyond the last": (
        lambda f: f["Run"].attrs.__setitem__("next_output", np.int64(7)),
        "/Run/@next_output",
        "not the next",
    ),
    "scene of 5 MiB": (lambda f: f["Run"].attrs.__setitem__("scene", "#" * (5 << 20)), "/Run/@scene", "at most"),
}


@pytest.mark.parametrize("case", CHECKPOINT_CASES)
def test_invalid_checkpoint_is_refused_on_resume(case, sod_run, tmp_path, capsys):
    mutate, dataset, words = CHECKPOINT_CASES[case]
    out, ckpt = copy_run(sod_run, tmp_path)
    with h5py.File(ckpt, "r+") as f:
        mutate(f)
    line = refused_resume(out, capsys, ckpt.name, dataset, words)
    assert line.startswith(f"warpsph: error: {ckpt}")


def _other_file(tmp_path, name="other.hdf5") -> Path:
    """A file outside the run holding valid-looking masses (what a link would silently read)."""
    path = tmp_path / name
    with h5py.File(path, "w") as g:
        g.create_dataset("Masses", data=np.full(N, 1e-3))
    return path


def test_links_and_virtual_datasets_out_of_a_checkpoint_are_refused(sod_run, tmp_path, capsys):
    other = _other_file(tmp_path)
    layouts = {
        "external link": lambda state: state.__setitem__("Masses", h5py.ExternalLink(str(other), "/Masses")),
        "virtual dataset": lambda state: state.create_virtual_dataset("Masses", _vds_layout(other)),
        "external storage": lambda state: state.create_dataset(
            "Masses", shape=(N,), dtype="f8", external=[(str(other), 0, N * 8)]
        ),
    }
    for kind, make in [*layouts.items(), ("external group link", None)]:
        out, ckpt = copy_run(sod_run, tmp_path / kind.replace(" ", "_"))
        with h5py.File(ckpt, "r+") as f:
            if kind == "external group link":  # the whole /State group lives elsewhere
                with h5py.File(other, "a") as g:
                    f.copy(f["State"], g, "State")
                del f["State"]
                f["State"] = h5py.ExternalLink(str(other), "/State")
            else:
                del f["State/Masses"]
                make(f["State"])
        words = {
            "external link": "external link",
            "external group link": "external link",
            "virtual dataset": "virtual dataset",
            "external storage": "external files",
        }[kind]
        refused_resume(out, capsys, ckpt.name, "/State", words, "not followed")


def _vds_layout(other: Path):
    layout = h5py.VirtualLayout(shape=(N,), dtype="f8")
    layout[:] = h5py.VirtualSource(str(other), "Masses", shape=(N,))
    return layout


def test_soft_links_inside_a_checkpoint_are_followed_and_cycles_refused(sod_run, tmp_path, capsys):
    out, ckpt = copy_run(sod_run, tmp_path / "inside")
    with h5py.File(ckpt, "r+") as f:
        f.move("State/Masses", "Moved")
        f["State/Masses"] = h5py.SoftLink("/Moved")
    assert warpsph_main(["--resume", str(out), *RESUME_ARGS]) == 0  # the same values, found in the file
    out, ckpt = copy_run(sod_run, tmp_path / "cycle")
    with h5py.File(ckpt, "r+") as f:
        del f["State/Masses"]
        f["State/Masses"] = h5py.SoftLink("/State/Loop")
        f["State/Loop"] = h5py.SoftLink("/State/Masses")
    refused_resume(out, capsys, ckpt.name, "soft links nested deeper")


def test_invalid_newest_checkpoint_is_refused_not_skipped(sod_run, tmp_path, capsys):
    """An older good checkpoint is not used silently when the newest is a warpsph checkpoint
    with invalid contents; a newest file that is no checkpoint at all (cut short) is skipped."""
    out, ckpt = copy_run(sod_run, tmp_path)
    newer = ckpt.with_name(f"checkpoint_{int(ckpt.stem.split('_')[-1]) + 1:09d}.hdf5")
    shutil.copy(ckpt, newer)
    with h5py.File(newer, "r+") as f:
        f["State/SmoothingLengths"][0] = -1.0
    refused_resume(out, capsys, newer.name, "/State/SmoothingLengths", "not > 0")
    newer.write_bytes(ckpt.read_bytes()[:1000])  # torn: not readable as HDF5 at all
    assert warpsph_main(["--resume", str(out), *RESUME_ARGS]) == 0
    assert json.loads((out / "summary.json").read_text())["resumed_from"] == str(ckpt)


def test_resume_of_a_crafted_checkpoint_end_to_end_has_no_traceback(sod_run, tmp_path):
    out, ckpt = copy_run(sod_run, tmp_path)
    with h5py.File(ckpt, "r+") as f:
        replace(f["State"], "Y", shape=(HUGE, 7), chunks=(4096, 7), dtype="f8", compression="gzip")
        del f["State/F"]
        f["State/F"] = h5py.ExternalLink(str(tmp_path / "elsewhere.hdf5"), "/F")
    before = folder_state(out)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "warpsph", "--resume", str(out), *RESUME_ARGS],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    line = one_line(proc.stderr)
    assert proc.returncode == 2 and ckpt.name in line and "/State/F" in line and "external link" in line
    assert folder_state(out) == before


# --------------------------------------------------------------------------- snapshot bodies and lab files


def planet_scene(tmp_path, body: dict, relax: dict | None = None) -> Path:
    import yaml

    raw = {
        "scene": {"name": "read-check"},
        "units": {"system": "SI"},
        "initial": {"kind": "planets", "bodies": [body], "relax": {"cache_dir": "cache", **(relax or {})}},
        "gravity": {"G": 6.674e-11},
        "time": {"t_end": 100.0, "output_interval": 50.0},
    }
    path = tmp_path / "planet.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture(scope="module")
def planet_snapshot(tmp_path_factory):
    """A 3-D snapshot of a 100-particle planet (SI), usable as a body."""
    from warpsph.initial.planets import planets_setup

    folder = tmp_path_factory.mktemp("planet")
    scene = warpsph.load_scene(
        planet_scene(folder, {"particles": 100, "mass": 6e24, "radius": 6.4e6}, {"dynamical_times": 0, "cache": False})
    )
    setup = planets_setup(scene)
    from warpsph.io.snapshot import write_snapshot

    p, u = setup.particles, setup.units
    path = folder / "body.hdf5"
    particles = {
        "positions": p.positions * u.length,
        "velocities": p.velocities * u.velocity,
        "masses": p.masses * u.mass,
        "smoothing_length": p.smoothing_length * u.length,
        "internal_energy": np.full(p.count, 1e6),
        "density": np.ones(p.count),
        "pressure": np.ones(p.count),
        "particle_id": p.particle_id,
        "body": None,
    }
    write_snapshot(path, particles, 0.0, 3, u, scene.data)
    return path


SNAPSHOT_CASES = {
    "negative mass": (lambda f: f["PartType0/Masses"].__setitem__(0, -5.0), "/PartType0/Masses", "not > 0"),
    "zero h": (lambda f: f["PartType0/SmoothingLengths"].__setitem__(4, 0.0), "/PartType0/SmoothingLengths", "not > 0"),
    "negative energy": (
        lambda f: f["PartType0/InternalEnergies"].__setitem__(1, -1.0),
        "/PartType0/InternalEnergies",
        "negative",
    ),
    "inf velocity": (
        lambda f: f["PartType0/Velocities"].__setitem__((0, 2), np.inf),
        "/PartType0/Velocities",
        "non-finite",
    ),
    "string masses": (
        lambda f: replace(f["PartType0"], "Masses", data=np.array([b"x"] * 100)),
        "/PartType0/Masses",
        "strings",
    ),
    "2-D coordinates": (
        lambda f: replace(f["PartType0"], "Coordinates", data=np.ones((100, 2))),
        "/PartType0/Velocities",
        "shape (100, 3)",
    ),
    "masses of 2^40 rows": (
        lambda f: replace(f["PartType0"], "Masses", shape=(HUGE,), chunks=(4096,), dtype="f8", compression="gzip"),
        "/PartType0/Masses",
        "shape",
    ),
    "external link": (
        lambda f: (
            f["PartType0"].__delitem__("Masses")
            or f["PartType0"].__setitem__("Masses", h5py.ExternalLink("elsewhere.hdf5", "/Masses"))
        ),
        "/PartType0/Masses",
        "external link",
    ),
    "zero length unit": (
        lambda f: f["Units"].attrs.__setitem__("Unit length in cgs (U_L)", np.array([0.0])),
        "Unit length",
        "finite number > 0",
    ),
    "NaN time": (lambda f: f["Header"].attrs.__setitem__("Time", np.array([np.nan])), "/Header/@Time", "not finite"),
    "dimension 7": (
        lambda f: f["Header"].attrs.__setitem__("Dimension", np.array([7], dtype=np.int32)),
        "/Header/@Dimension",
        "1, 2 or 3",
    ),
}


@pytest.mark.parametrize("case", SNAPSHOT_CASES)
def test_invalid_snapshot_body_is_refused(case, planet_snapshot, tmp_path, capsys):
    mutate, dataset, words = SNAPSHOT_CASES[case]
    body = tmp_path / "body.hdf5"
    shutil.copy(planet_snapshot, body)
    with h5py.File(body, "r+") as f:
        mutate(f)
    scene = planet_scene(tmp_path, {"source": "snapshot", "file": "body.hdf5"})
    capsys.readouterr()
    code = warpsph_main([str(scene), "--out", str(tmp_path / "out"), "--quiet"])
    line = one_line(capsys.readouterr().err)
    assert code == 2 and "initial.bodies[0].file" in line and str(body) in line and dataset in line and words in line, (
        line
    )
    assert not (tmp_path / "out").exists()


def test_valid_snapshot_body_is_accepted(planet_snapshot, tmp_path):
    from warpsph.initial.planets import load_body

    scene = warpsph.load_scene(planet_scene(tmp_path, {"source": "snapshot", "file": str(planet_snapshot)}))
    assert len(load_body(Params.from_scene(scene), 0).masses) == 100


def test_huge_lab_planet_file_is_refused_before_reading(tmp_path, capsys):
    huge = tmp_path / "Planet.dat"
    with open(huge, "wb") as f:
        f.truncate(50 << 30)  # 50 GiB, sparse: no disk used, no byte read
    with pytest.raises(SceneError, match=rf"{huge}: {50 << 30} bytes; a planet file is at most {MAX_FILE_BYTES} bytes"):
        read_lab_planet(huge)
    scene = planet_scene(tmp_path, {"source": "lab_file", "file": "Planet.dat"})
    capsys.readouterr()
    assert warpsph_main([str(scene), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "initial.bodies[0].file" in one_line(capsys.readouterr().err)
    fifo = tmp_path / "fifo.dat"
    os.mkfifo(fifo)
    with pytest.raises(SceneError, match="not a regular file"):
        read_lab_planet(fifo)  # would block for ever if opened


# --------------------------------------------------------------------------- the renderer


def snapshot_only_run(sod_run, tmp_path) -> Path:
    """A copy of the sod run without its VTK frames: the renderer reads the snapshots."""
    out = tmp_path / "render_run"
    shutil.copytree(sod_run, out, ignore=shutil.ignore_patterns("frames", "frames.pvd", "checkpoints"))
    return out


def _all_snapshots(out, mutate):
    for path in sorted((out / "snapshots").glob("*.hdf5")):
        with h5py.File(path, "r+") as f:
            mutate(f)


def _empty(f):
    for name in list(f["PartType0"]):
        dtype = f["PartType0"][name].dtype
        shape = (0,) + f["PartType0"][name].shape[1:]
        replace(f["PartType0"], name, shape=shape, dtype=dtype)


RENDER_CASES = {
    "0 particles": (_empty, "/PartType0/Coordinates", "no particles"),
    "2^40 rows everywhere": (
        lambda f: [
            replace(
                f["PartType0"],
                name,
                shape=(HUGE, 3) if name in ("Coordinates", "Velocities") else (HUGE,),
                chunks=(4096, 3) if name in ("Coordinates", "Velocities") else (4096,),
                dtype="f8",
                compression="gzip",
            )
            for name in list(f["PartType0"])
        ],
        "/PartType0/",
        "refused before reading",
    ),
    "compound densities": (
        lambda f: replace(f["PartType0"], "Densities", data=np.zeros(400, dtype=[("a", "f8"), ("b", "f8")])),
        "/PartType0/Densities",
        "compound",
    ),
    "short densities": (
        lambda f: replace(f["PartType0"], "Densities", data=np.ones(17)),
        "/PartType0/Densities",
        "shape (17,)",
    ),
    "external link": (
        lambda f: (
            f["PartType0"].__delitem__("Densities")
            or f["PartType0"].__setitem__("Densities", h5py.ExternalLink("x.hdf5", "/D"))
        ),
        "/PartType0/Densities",
        "external link",
    ),
    "NaN time": (lambda f: f["Header"].attrs.__setitem__("Time", np.array([np.nan])), "/Header/@Time", "not finite"),
}


@pytest.mark.parametrize("case", RENDER_CASES)
def test_render_refuses_invalid_snapshots(case, sod_run, tmp_path, capsys):
    from render.cli import main as render_main

    mutate, dataset, words = RENDER_CASES[case]
    out = snapshot_only_run(sod_run, tmp_path)
    _all_snapshots(out, mutate)
    before = folder_state(out)
    capsys.readouterr()
    code = render_main([str(out), "--no-progress"])
    line = one_line(capsys.readouterr().err)
    assert (
        code == 2
        and line.startswith("render: error: ")
        and "snapshot_0000" in line
        and dataset in line
        and words in line
    ), line
    assert folder_state(out) == before


def test_render_of_a_declared_2_40_row_snapshot_end_to_end(sod_run, tmp_path):
    out = snapshot_only_run(sod_run, tmp_path)
    _all_snapshots(out, RENDER_CASES["2^40 rows everywhere"][0])
    proc = subprocess.run(
        [sys.executable, "-m", "render", str(out), "--no-progress"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=120,
    )
    line = one_line(proc.stderr)
    assert proc.returncode == 2 and "refused before reading" in line


# --------------------------------------------------------------------------- the relaxed-planet cache


def _relax_once(tmp_path, monkeypatch, mass=6e24):
    """A planets scene whose body is relaxed (0.2 t_dyn, 60 particles) into tmp_path/cache;
    returns the scene, its cache entry and a counter of later relaxations."""
    from warpsph.initial import relax
    from warpsph.initial.planets import planets_setup

    path = planet_scene(
        tmp_path, {"particles": 60, "mass": mass, "radius": 6.4e6}, {"dynamical_times": 0.2, "max_dynamical_times": 0.2}
    )
    scene = warpsph.load_scene(path)
    first = planets_setup(scene).particles
    entries = list((tmp_path / "cache").glob("planet-*.hdf5"))
    assert len(entries) == 1
    calls = []
    real = relax.relax_body
    monkeypatch.setattr(relax, "relax_body", lambda *a, **k: calls.append(1) or real(*a, **k))
    return scene, entries[0], calls, first


def _rechecksum(f):
    """Make the stored checksum match the (changed) particle data: a crafted entry that only the
    body checks can refuse."""
    from warpsph.initial.planets import _particle_digest
    from warpsph.io.snapshot import DATASETS

    data = {name: f["PartType0"][name][...] for name in DATASETS}
    f["RelaxedPlanet"].attrs["sha256"] = _particle_digest(data, f["Header"].attrs["Shift"])


def _one_point(f):
    f["PartType0/Coordinates"][...] = f["PartType0/Coordinates"][0]
    _rechecksum(f)


def _double_mass(f):
    f["PartType0/Masses"][...] = 2 * f["PartType0/Masses"][...]
    _rechecksum(f)


CACHE_CASES = {
    # name: (mutation of the cache entry, words of the notice)
    "every particle at one point": (_one_point, "share one position"),
    "another mass, checksum redone": (_double_mass, "total mass"),
    "particles changed": (lambda f: f["PartType0/Masses"].__setitem__(0, 1.0), "do not match its checksum"),
    "key of another body": (
        lambda f: f["RelaxedPlanet"].attrs.__setitem__("key", f["RelaxedPlanet"].attrs["key"].replace("60", "61")),
        "made for another body",
    ),
    "no key (an earlier warpsph)": (lambda f: f.__delitem__("RelaxedPlanet"), "no /RelaxedPlanet group"),
    "negative h, checksum redone": (
        lambda f: f["PartType0/SmoothingLengths"].__setitem__(0, -1.0) or _rechecksum(f),
        "not > 0",
    ),
    "NaN energy, checksum redone": (
        lambda f: f["PartType0/InternalEnergies"].__setitem__(0, np.nan) or _rechecksum(f),
        "non-finite",
    ),
    "2^40 rows": (
        lambda f: replace(f["PartType0"], "Masses", shape=(HUGE,), chunks=(4096,), dtype="f8", compression="gzip"),
        "shape",
    ),
    "external link": (
        lambda f: (
            f["PartType0"].__delitem__("Masses")
            or f["PartType0"].__setitem__("Masses", h5py.ExternalLink("other.hdf5", "/Masses"))
        ),
        "external link",
    ),
    "virtual dataset": (
        lambda f: (
            f["PartType0"].__delitem__("Masses") or f["PartType0"].create_virtual_dataset("Masses", _vds_layout_of(60))
        ),
        "virtual dataset",
    ),
    "not HDF5": (None, "not an HDF5 file"),
}


def _vds_layout_of(n):
    layout = h5py.VirtualLayout(shape=(n,), dtype="f8")
    layout[:] = h5py.VirtualSource("other.hdf5", "Masses", shape=(n,))
    return layout


@pytest.mark.parametrize("case", CACHE_CASES)
def test_bad_cache_entry_is_ignored_with_one_notice_and_relaxed_again(case, tmp_path, monkeypatch, capsys):
    from warpsph.initial.planets import planets_setup

    scene, entry, calls, first = _relax_once(tmp_path, monkeypatch)
    mutate, words = CACHE_CASES[case]
    if mutate is None:
        entry.write_bytes(b"not an HDF5 file\n" * 10)
    else:
        with h5py.File(entry, "r+") as f:
            mutate(f)
    capsys.readouterr()
    again = planets_setup(scene).particles
    notices = [line for line in capsys.readouterr().err.splitlines() if "ignoring the cached planet" in line]
    assert len(notices) == 1 and str(entry) in notices[0] and words in notices[0], notices
    assert len(calls) == 1  # relaxed again, with the same result as the first time
    for name in ("positions", "masses", "internal_energy", "smoothing_length"):
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name), err_msg=name)
    # the entry was rewritten: the next run reads it without a notice or a relaxation
    planets_setup(scene)
    assert len(calls) == 1 and "ignoring" not in capsys.readouterr().err


def test_cache_entry_of_another_mass_under_this_name_is_not_used(tmp_path, monkeypatch, capsys):
    """A relaxed planet of another mass copied over this body's entry: the stored key differs."""
    from warpsph.initial.planets import planets_setup

    (tmp_path / "other").mkdir()
    other_scene, other_entry, _, _ = _relax_once(tmp_path / "other", monkeypatch, mass=3e24)
    scene, entry, calls, first = _relax_once(tmp_path, monkeypatch)
    shutil.copy(other_entry, entry)
    capsys.readouterr()
    again = planets_setup(scene).particles
    assert "made for another body" in capsys.readouterr().err and len(calls) == 1
    np.testing.assert_array_equal(again.masses, first.masses)


def test_run_with_a_bad_cache_entry_ends_with_the_right_planet(tmp_path, monkeypatch, capsys):
    """Through the command line: exit 0, one notice, the run's planet is the relaxed one."""
    scene, entry, calls, first = _relax_once(tmp_path, monkeypatch)
    with h5py.File(entry, "r+") as f:
        _one_point(f)
    capsys.readouterr()
    assert warpsph_main([str(tmp_path / "planet.yaml"), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err.count("ignoring the cached planet") == 1 and len(calls) == 1
    snap = warpsph.read_snapshot(sorted((tmp_path / "out" / "snapshots").glob("*.hdf5"))[0])
    assert len(np.unique(snap["positions"], axis=0)) == 60
