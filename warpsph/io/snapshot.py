"""HDF5 snapshots in SWIFT's layout, so that tools reading SWIFT snapshots read ours.

    /Header      attrs Time, Dimension, NumPart_Total, NumPart_ThisFile, BoxSize, Code, Scene
    /Units       attrs "Unit length in cgs (U_L)", ... and length_unit/mass_unit/time_unit names
    /Parameters  the resolved scene, flattened to attrs "section.key"
    /PartType0   Coordinates, Velocities, Masses, SmoothingLengths, InternalEnergies, Densities,
                 Pressures, ParticleIDs [, BodyIDs]
    /Diagnostics optional attrs (energies, momenta, ...)
Values are in the scene's units. Files are written atomically.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import SceneError
from .atomic import DeferredSync, atomic_write_bytes, hdf5_image, memory_hdf5, memory_name

DATASETS = {
    "Coordinates": "positions",
    "Velocities": "velocities",
    "Masses": "masses",
    "SmoothingLengths": "smoothing_length",
    "InternalEnergies": "internal_energy",
    "Densities": "density",
    "Pressures": "pressure",
    "ParticleIDs": "particle_id",
}


def _flatten(prefix: str, node, out: dict) -> None:
    if isinstance(node, dict):
        for key, value in node.items():
            _flatten(f"{prefix}.{key}" if prefix else key, value, out)
    else:
        out[prefix] = json.dumps(node) if isinstance(node, (list, dict)) or node is None else node


def snapshot_layout(particles: dict, time: float, dimension: int, units, scene_data: dict, diagnostics: dict | None = None) -> "Layout":
    """What one snapshot holds (groups, attributes, datasets), before it is written;
    ``particles`` holds host arrays in scene units (keys of DATASETS)."""
    n = len(particles["masses"])
    positions = particles["positions"]
    box = (positions.max(axis=0) - positions.min(axis=0)) if n else np.zeros(3)
    f = Layout()
    header = f.create_group("Header")
    header.attrs["Time"] = float(time)
    header.attrs["Dimension"] = int(dimension)
    header.attrs["NumPart_Total"] = np.array([n, 0, 0, 0, 0, 0], dtype=np.uint64)
    header.attrs["NumPart_ThisFile"] = np.array([n, 0, 0, 0, 0, 0], dtype=np.uint64)
    header.attrs["NumFilesPerSnapshot"] = 1
    header.attrs["BoxSize"] = box.astype(np.float64)
    header.attrs["Code"] = "warpsph"
    header.attrs["Scene"] = scene_data["scene"]["name"]
    units_group = f.create_group("Units")
    for key, value in units.cgs_attributes().items():
        units_group.attrs[key] = value
    params = f.create_group("Parameters")
    flat: dict = {}
    _flatten("", scene_data, flat)
    for key, value in flat.items():
        params.attrs[key] = value
    part = f.create_group("PartType0")
    for name, key in DATASETS.items():
        part.create_dataset(name, data=np.asarray(particles[key]), track_times=False)
    if particles.get("body") is not None:
        part.create_dataset("BodyIDs", data=np.asarray(particles["body"], dtype=np.int32), track_times=False)
    if diagnostics:
        diag = f.create_group("Diagnostics")
        for key, value in diagnostics.items():
            diag.attrs[key] = value
    return f


def write_snapshot(path, particles: dict, time: float, dimension: int, units, scene_data: dict, diagnostics: dict | None = None) -> None:
    """Write one snapshot; ``particles`` holds host arrays in scene units (keys of DATASETS)."""
    atomic_write_bytes(path, snapshot_layout(particles, time, dimension, units, scene_data, diagnostics).image())


class SnapshotWriter:
    """A run's snapshots, written fast: the first is built from its layout; each later one
    starts from the previous file's bytes and overwrites in place only the attributes and
    datasets whose values changed (same type and shape; anything else is built afresh).
    HDF5 takes about 0.1 ms to create an attribute and a snapshot has about 80 (most of them
    the scene's parameters, the same in every snapshot), against a few microseconds to
    overwrite one. An overwritten file holds the same bytes as one built afresh
    (tests/test_vtk_io.py)."""

    def __init__(self, defer: DeferredSync | None = None):
        self.defer = defer
        self._last: tuple[Layout, bytes] | None = None

    def write(self, path, particles: dict, time: float, dimension: int, units, scene_data: dict, diagnostics: dict | None = None) -> None:
        layout = snapshot_layout(particles, time, dimension, units, scene_data, diagnostics)
        image = None
        if self._last is not None:
            image = layout.refill(*self._last)
        if image is None:
            image = layout.image()
        atomic_write_bytes(path, image, self.defer)
        self._last = (layout, image)


class Layout:
    """A group of an HDF5 file to be: attributes, datasets and subgroups in creation order
    (``create_group``, ``attrs[name] = value``, ``create_dataset`` as in h5py)."""

    def __init__(self):
        self.attrs: dict = {}
        self.datasets: dict[str, tuple[np.ndarray, dict]] = {}
        self.groups: dict[str, Layout] = {}

    def create_group(self, name: str) -> "Layout":
        self.groups[name] = group = Layout()
        return group

    def create_dataset(self, name: str, data, **options) -> None:
        self.datasets[name] = (np.asarray(data), options)

    def image(self) -> bytes:
        """The bytes of an HDF5 file holding this layout, built in memory."""
        f = memory_hdf5()
        try:
            self._write(f)
        except BaseException:
            f.close()
            raise
        return hdf5_image(f)

    def _write(self, group) -> None:
        for name, value in self.attrs.items():
            group.attrs[name] = value
        for name, sub in self.groups.items():
            sub._write(group.create_group(name))
        for name, (data, options) in self.datasets.items():
            group.create_dataset(name, data=data, **options)

    def refill(self, before: "Layout", image: bytes) -> bytes | None:
        """The bytes of this layout made from ``image`` (the bytes of layout ``before``) by
        overwriting what changed; None where anything differs in more than its values."""
        if not self._same_shape(before):
            return None
        import h5py

        fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
        fapl.set_fapl_core(backing_store=False)
        fapl.set_file_image(image)
        fid = h5py.h5f.open(memory_name().encode(), h5py.h5f.ACC_RDWR, fapl=fapl)
        try:  # h5py's low-level calls: its File and Group objects cost ~0.1 ms per access
            self._overwrite(h5py.h5g.open(fid, b"/"), before)
            h5py.h5f.flush(fid)
            return fid.get_file_image()
        finally:
            fid.close()

    def _same_shape(self, before: "Layout") -> bool:
        if list(self.attrs) != list(before.attrs) or list(self.groups) != list(before.groups) or list(self.datasets) != list(before.datasets):
            return False
        for name, value in self.attrs.items():
            if not _same_value(value, before.attrs[name]) and not _overwritable(value, before.attrs[name]):
                return False
        for name, (data, options) in self.datasets.items():
            old, old_options = before.datasets[name]
            if data.shape != old.shape or data.dtype != old.dtype or options != old_options:
                return False
        return all(sub._same_shape(before.groups[name]) for name, sub in self.groups.items())

    def _overwrite(self, gid, before: "Layout") -> None:
        """Write the changed values into the open group ``gid`` (an h5py GroupID)."""
        import h5py

        for name, value in self.attrs.items():
            if not _same_value(value, before.attrs[name]):
                attr = h5py.h5a.open(gid, name.encode())
                attr.write(np.ascontiguousarray(value, dtype=attr.dtype))
        for name, sub in self.groups.items():
            sub._overwrite(h5py.h5g.open(gid, name.encode()), before.groups[name])
        for name, (data, _) in self.datasets.items():
            if not np.array_equal(data, before.datasets[name][0]):
                dataset = h5py.h5d.open(gid, name.encode())
                dataset.write(h5py.h5s.ALL, h5py.h5s.ALL, np.ascontiguousarray(data))


def _same_value(a, b) -> bool:
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    return a == b


def _overwritable(a, b) -> bool:
    """A changed attribute value that can be written over the old one: a number of the same
    Python type or an array of the same dtype and shape (strings change their storage)."""
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and a.dtype.kind in "biuf"
    return type(a) is type(b) and isinstance(a, (int, float, np.integer, np.floating)) and not isinstance(a, bool)


def read_snapshot(path) -> dict:
    """Read a warpsph (or SWIFT-layout) snapshot; bad files raise SceneError naming the dataset."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such snapshot file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise SceneError(f"{path}: not an HDF5 file (or truncated)") from None
    with f:
        if "PartType0" not in f or "Header" not in f:
            raise SceneError(f"{path}: not a snapshot (expected groups /Header and /PartType0)")
        out = {"time": float(f["Header"].attrs.get("Time", 0.0)), "dimension": int(f["Header"].attrs.get("Dimension", 3))}
        units = {k: f["Units"].attrs[k] for k in f["Units"].attrs} if "Units" in f else {}
        out["units"] = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in units.items()}
        part = f["PartType0"]
        n = None
        for name, key in DATASETS.items():
            if name not in part:
                raise SceneError(f"{path}: missing dataset /PartType0/{name}")
            try:
                data = part[name][...]
            except OSError:
                raise SceneError(f"{path}: dataset /PartType0/{name} cannot be read (truncated file?)") from None
            if n is None:
                n = len(data)
            if len(data) != n:
                raise SceneError(f"{path}: /PartType0/{name} has {len(data)} rows, expected {n}")
            if data.dtype.kind == "f" and not np.all(np.isfinite(data)):
                bad = int(np.argwhere(~np.isfinite(data.reshape(len(data), -1)).any(axis=1))[0, 0])
                raise SceneError(f"{path}: /PartType0/{name} holds a non-finite value (row {bad})")
            out[key] = data
        out["body"] = part["BodyIDs"][...] if "BodyIDs" in part else None
    if n == 0:
        raise SceneError(f"{path}: the snapshot holds no particles")
    return out
