"""VTK XML frames (.vtp) and the .pvd collection: read back with pyvista, exactly."""

from __future__ import annotations

import pathlib
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from warpsph.io import atomic
from warpsph.io.vtk import PvdWriter, read_pvd, write_vtp

pv = pytest.importorskip("pyvista")


def _random_frame(rng, n, pos_dtype=np.float64):
    positions = rng.normal(size=(n, 3)).astype(pos_dtype)
    data = {
        "density": rng.random(n) * 1e4,  # float64 (N,)
        "pressure": (rng.random(n) * 1e10).astype(np.float32),  # float32 (N,)
        "velocity": rng.normal(size=(n, 3)) * 1e3,  # float64 (N, 3)
        "accel32": rng.normal(size=(n, 3)).astype(np.float32),  # float32 (N, 3)
        "particle_id": rng.permutation(n).astype(np.int64) + 2**40,  # int64 beyond 32 bits
        "body": rng.integers(0, 2, n).astype(np.int32),  # int32
        "cells": rng.integers(-5, 5, (n, 3)).astype(np.int64),  # int64 (N, 3)
    }
    return positions, data


@pytest.mark.parametrize("pos_dtype", [np.float64, np.float32])
def test_vtp_roundtrip_exact(tmp_path, pos_dtype):
    rng = np.random.default_rng(1)
    n = 257
    positions, data = _random_frame(rng, n, pos_dtype)
    path = tmp_path / "frames" / "frame_00000.vtp"
    write_vtp(path, positions, data, time=1234.5678)

    mesh = pv.read(path)
    assert mesh.n_points == n
    assert mesh.n_cells == n and mesh.n_verts == n
    assert {mesh.GetCellType(i) for i in range(n)} == {1}  # VTK_VERTEX
    assert mesh.points.dtype == pos_dtype
    np.testing.assert_array_equal(mesh.points, positions)
    assert set(mesh.point_data.keys()) == set(data)
    for name, arr in data.items():
        got = np.asarray(mesh.point_data[name])
        assert got.dtype == arr.dtype, name
        assert got.shape == arr.shape, name
        np.testing.assert_array_equal(got, arr, err_msg=name)
    assert mesh.field_data["TimeValue"].tolist() == [1234.5678]
    # Nothing but the frame in the folder (the temporary file was renamed).
    assert [p.name for p in path.parent.iterdir()] == ["frame_00000.vtp"]


def test_vtp_non_native_byte_order_and_bool(tmp_path):
    n = 10
    big = np.arange(n, dtype=">f8") * 0.5
    flags = np.arange(n) % 3 == 0
    write_vtp(tmp_path / "f.vtp", np.zeros((n, 3)), {"big": big, "flag": flags}, 0.0)
    mesh = pv.read(tmp_path / "f.vtp")
    np.testing.assert_array_equal(mesh["big"], big.astype("<f8"))
    assert mesh["flag"].dtype == np.uint8
    np.testing.assert_array_equal(mesh["flag"], flags.astype(np.uint8))


def test_vtp_1d_positions_padded(tmp_path):
    x = np.linspace(-0.5, 0.5, 11)
    write_vtp(tmp_path / "f.vtp", x[:, None], {"density": np.ones(11)}, 0.25)
    mesh = pv.read(tmp_path / "f.vtp")
    np.testing.assert_array_equal(mesh.points[:, 0], x)
    assert not mesh.points[:, 1:].any()


def test_vtp_empty(tmp_path):
    write_vtp(tmp_path / "f.vtp", np.zeros((0, 3)), {"density": np.zeros(0)}, 0.0)
    assert pv.read(tmp_path / "f.vtp").n_points == 0


@pytest.mark.parametrize(
    ("positions", "data", "time", "match"),
    [
        (np.zeros((4, 3)), {"a": np.zeros(5)}, 0.0, "expected 4"),
        (np.zeros((4, 3)), {"a": np.zeros(4, dtype=np.complex128)}, 0.0, "not supported"),
        (np.zeros((4, 3)), {"a": np.zeros((4, 2, 2))}, 0.0, "shape"),
        (np.zeros((4, 4)), {}, 0.0, "positions"),
        (np.zeros((4, 3)), {}, float("nan"), "finite"),
    ],
)
def test_vtp_bad_input(tmp_path, positions, data, time, match):
    with pytest.raises(ValueError, match=match):
        write_vtp(tmp_path / "f.vtp", positions, data, time)
    assert list(tmp_path.iterdir()) == []


def test_pvd_times_frames_and_valid_after_every_add(tmp_path):
    rng = np.random.default_rng(2)
    times = [0.0, 0.1, 0.25, 1.0 / 3.0, 7.5e5]
    pvd = PvdWriter(tmp_path / "frames.pvd")
    densities = []
    for k, t in enumerate(times):
        positions, data = _random_frame(rng, 50)
        densities.append(data["density"])
        frame = tmp_path / "frames" / f"frame_{k:05d}.vtp"
        write_vtp(frame, positions, data, t)
        pvd.add(t, frame)
        # Valid after every add: parses, lists exactly the frames so far.
        root = ET.parse(tmp_path / "frames.pvd").getroot()
        files = [ds.get("file") for ds in root.iter("DataSet")]
        assert files == [f"frames/frame_{i:05d}.vtp" for i in range(k + 1)]

    reader = pv.get_reader(tmp_path / "frames.pvd")
    assert reader.number_time_points == len(times)
    assert reader.time_values == pytest.approx(times, rel=0, abs=0)
    for k, t in enumerate(times):
        reader.set_active_time_value(t)
        mesh = reader.read()[0]
        np.testing.assert_array_equal(mesh["density"], densities[k])

    entries = read_pvd(tmp_path / "frames.pvd")
    assert [t for t, _ in entries] == times
    assert [p for _, p in entries] == [tmp_path / "frames" / f"frame_{k:05d}.vtp" for k in range(len(times))]
    assert [p for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp files left


def test_pvd_keep_existing_and_truncate(tmp_path):
    for k in range(3):
        write_vtp(tmp_path / f"f{k}.vtp", np.zeros((1, 3)), {}, k)
    w = PvdWriter(tmp_path / "a.pvd")
    for k in range(3):
        w.add(float(k), tmp_path / f"f{k}.vtp")
    resumed = PvdWriter(tmp_path / "a.pvd", keep_existing=True)
    assert resumed.entries == [(0.0, "f0.vtp"), (1.0, "f1.vtp"), (2.0, "f2.vtp")]
    resumed.truncate(1.0)
    assert [t for t, _ in read_pvd(tmp_path / "a.pvd")] == [0.0, 1.0]


def test_read_pvd_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_pvd(tmp_path / "missing.pvd")
    (tmp_path / "bad.pvd").write_text("<VTKFile type='Collection'><Collection>")
    with pytest.raises(ValueError, match="not a valid"):
        read_pvd(tmp_path / "bad.pvd")


def test_crash_mid_vtp_write_keeps_previous_file(tmp_path, monkeypatch):
    rng = np.random.default_rng(3)
    path = tmp_path / "frame.vtp"
    positions, data = _random_frame(rng, 100)
    write_vtp(path, positions, data, 1.0)
    before = path.read_bytes()

    real_write_all = atomic._write_all

    def crashing(fd, data):
        """The disk dies after the header and part of the data are written."""
        real_write_all(fd, data[: len(data) // 3])
        raise OSError("disk on fire")

    monkeypatch.setattr(atomic, "_write_all", crashing)
    positions2, data2 = _random_frame(rng, 100)
    with pytest.raises(OSError, match="disk on fire"):
        write_vtp(path, positions2, data2, 2.0)
    monkeypatch.undo()

    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["frame.vtp"]  # temporary file removed
    np.testing.assert_array_equal(pv.read(path)["density"], data["density"])


def test_crash_mid_pvd_write_keeps_previous_file(tmp_path, monkeypatch):
    w = PvdWriter(tmp_path / "frames.pvd")
    write_vtp(tmp_path / "f0.vtp", np.zeros((1, 3)), {}, 0.0)
    w.add(0.0, tmp_path / "f0.vtp")
    before = (tmp_path / "frames.pvd").read_text()

    def half_write(self, text, *a, **k):
        with open(self, "w") as f:
            f.write(text[: len(text) // 2])
        raise OSError("killed mid-write")

    monkeypatch.setattr(pathlib.Path, "write_text", half_write)
    with pytest.raises(OSError, match="killed"):
        w.add(1.0, tmp_path / "f0.vtp")
    monkeypatch.undo()
    assert (tmp_path / "frames.pvd").read_text() == before
    assert pv.get_reader(tmp_path / "frames.pvd").time_values == [0.0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f0.vtp", "frames.pvd"]


def test_writer_imports_no_vtk():
    code = (
        "import sys, warpsph.io.vtk; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('pyvista', 'vtk', 'vtkmodules')]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
