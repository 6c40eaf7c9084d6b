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

import h5py
import numpy as np

from ..errors import SceneError
from .atomic import atomic_hdf5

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


def write_snapshot(path, particles: dict, time: float, dimension: int, units, scene_data: dict, diagnostics: dict | None = None) -> None:
    """Write one snapshot; ``particles`` holds host arrays in scene units (keys of DATASETS)."""
    n = len(particles["masses"])
    positions = particles["positions"]
    box = (positions.max(axis=0) - positions.min(axis=0)) if n else np.zeros(3)
    with atomic_hdf5(path) as f:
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


def read_snapshot(path) -> dict:
    """Read a warpsph (or SWIFT-layout) snapshot; bad files raise SceneError naming the dataset."""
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
