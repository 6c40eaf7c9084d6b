"""Reading a run's output folder: the frames collection, HDF5 snapshots, scene and units.

Layout (written by the simulator)::

    OUT/scene.yaml  OUT/summary.json  OUT/frames.pvd  OUT/frames/frame_NNNNN.vtp
    OUT/snapshots/snapshot_NNNNN.hdf5   (SWIFT layout)

The frames rendered are the VTK frames (frames.pvd) or, for a run without them
(``output.vtk: false``), the snapshots, read as frames: their datasets under the VTK point-data
names (SNAPSHOT_ARRAYS), positions with Header/Shift taken off, in the same (scene) units.

Nothing here renders; pyvista is imported only to read a VTK frame.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from render.errors import RenderError
from render.units import Units
from warpsph.io.vtk import read_pvd

FRAMES_PVD = "frames.pvd"
SCENE_YAML = "scene.yaml"

#: /PartType0 dataset of a snapshot -> the VTK frame's point-data name of the same values
#: (warpsph/io/outputs.py writes both from one set of particle arrays)
SNAPSHOT_ARRAYS = {
    "Densities": "density",
    "Pressures": "pressure",
    "InternalEnergies": "internal_energy",
    "Velocities": "velocity",
    "Masses": "mass",
    "SmoothingLengths": "smoothing_length",
    "ParticleIDs": "particle_id",
    "BodyIDs": "body",
}


@dataclass
class Frame:
    """One frame: time, positions (N, 3), point arrays by name (those read) and the names of
    every point array its file holds (``available``; None: those read)."""

    time: float
    points: np.ndarray
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    available: tuple[str, ...] | None = None

    @property
    def names(self) -> list[str]:
        return sorted(self.arrays if self.available is None else self.available)

    def __len__(self) -> int:
        return int(self.points.shape[0])


def _attr_str(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.size == 1:
        return _attr_str(value.reshape(-1)[0])
    return str(value)


def _attr_scalar(value):
    arr = np.asarray(value)
    return arr.reshape(-1)[0].item() if arr.size >= 1 else None


def _number(path: Path) -> int:
    m = re.search(r"(\d+)$", path.stem)
    return int(m.group(1)) if m else -1


def _read_vtk_quietly(pv, path: Path):
    """pv.read(path) with VTK's own error printing switched off; a reader error (a truncated
    or damaged file) becomes one RenderError line naming the file."""
    import logging
    import warnings

    from vtkmodules.vtkCommonCore import vtkLogger, vtkObject

    display = vtkObject.GetGlobalWarningDisplay()
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)   # VTK has no getter: left off afterwards
    vtkObject.GlobalWarningDisplayOff()
    logging.disable(logging.CRITICAL)         # pyvista logs VTK's errors on the root logger
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mesh = pv.read(path)
    except Exception as exc:  # VTK raises various types for a bad file
        raise RenderError(f"{path}: cannot be read ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    finally:
        logging.disable(logging.NOTSET)
        vtkObject.SetGlobalWarningDisplay(display)
    errors = [w for w in caught if "error" in str(w.message).lower()]
    if errors:
        raise RenderError(f"{path}: cannot be read (truncated or damaged VTK file)")
    return mesh


class RunOutput:
    """An output folder of a run, opened for reading."""

    def __init__(self, out_dir):
        self.dir = Path(out_dir)
        try:
            found = self.dir.is_dir()
        except OSError as exc:  # a name too long, a parent folder that cannot be entered
            raise RenderError(f"{out_dir}: cannot be read as an output folder ({exc.strerror})") from None
        if not found:
            raise RenderError(f"{out_dir}: no such output folder")

    # --- frames -------------------------------------------------------------------------------
    @cached_property
    def vtk_frames(self) -> list[tuple[float, Path]]:
        """(time, path) of every frame listed in frames.pvd (empty if there is none)."""
        pvd = self.dir / FRAMES_PVD
        if not pvd.exists():
            return []
        try:
            entries = read_pvd(pvd)
        except ValueError as exc:
            raise RenderError(str(exc)) from None
        missing = [p for _, p in entries if not p.exists()]
        if missing:
            raise RenderError(f"{pvd}: lists {len(missing)} missing frame file(s), first {missing[0]}")
        return entries

    @cached_property
    def frames(self) -> list[tuple[float, Path]]:
        """(time, path) of the frames to render: the VTK frames, else the snapshots (a run with
        ``output.vtk: false``); empty if there are neither."""
        if self.vtk_frames:
            return self.vtk_frames
        return [(_snapshot_time(path), path) for path in self.snapshots]

    def require_frames(self) -> list[tuple[float, Path]]:
        if not self.frames:
            raise RenderError(f"{self.dir}: no frames ({FRAMES_PVD} and snapshots/snapshot_*.hdf5 missing or empty)")
        return self.frames

    def read_frame(self, index: int, arrays=None) -> Frame:
        """Frame ``index`` of :attr:`frames`. ``arrays``: the point-array names wanted (None: all);
        a snapshot reads only those, a VTK frame is read whole."""
        time, path = self.require_frames()[index]
        if path.suffix == ".hdf5":
            return _read_snapshot_frame(path, arrays)
        import pyvista as pv

        _check_complete(path, index)  # VTK reads a cut-off file with a screenful of errors
        mesh = _read_vtk_quietly(pv, path)
        names = mesh.point_data.keys()
        return Frame(float(time), np.asarray(mesh.points, dtype=np.float64),
                     {name: np.asarray(mesh.point_data[name]) for name in names if arrays is None or name in arrays},
                     tuple(names))

    # --- snapshots ----------------------------------------------------------------------------
    @cached_property
    def snapshots(self) -> list[Path]:
        return sorted((self.dir / "snapshots").glob("snapshot_*.hdf5"), key=_number)

    def read_snapshot(self, index: int = -1) -> dict:
        """Header attrs and PartType0 datasets of a snapshot, as ``{'Time':..., 'Coordinates':...}``."""
        import h5py

        if not self.snapshots:
            raise RenderError(f"{self.dir}: no snapshots/snapshot_*.hdf5")
        path = self.snapshots[index]
        try:
            with h5py.File(path, "r") as f:
                out = {k: _attr_scalar(v) for k, v in f["Header"].attrs.items()}
                for name, ds in f["PartType0"].items():
                    out[name] = ds[()]
                if "Coordinates" in out:
                    out["Coordinates"] = _positions(out["Coordinates"], f["Header"].attrs)
        except (OSError, KeyError) as exc:
            raise RenderError(f"{path}: not a readable snapshot ({exc})") from None
        out["path"] = path
        return out

    @cached_property
    def _first_snapshot_meta(self) -> dict:
        import h5py

        if not self.snapshots:
            return {}
        try:
            with h5py.File(self.snapshots[0], "r") as f:
                header = {k: _attr_scalar(v) for k, v in f["Header"].attrs.items()} if "Header" in f else {}
                units = {k: _attr_str(v) for k, v in f["Units"].attrs.items()} if "Units" in f else {}
        except OSError as exc:
            raise RenderError(f"{self.snapshots[0]}: not a readable snapshot ({exc})") from None
        return {"header": header, "units": units}

    # --- metadata -----------------------------------------------------------------------------
    @cached_property
    def units(self) -> Units:
        """Units from the first snapshot's /Units: SI when its cgs factors are those of m, kg and s
        (or, in the earlier layout, its length_unit names); dimensionless otherwise."""
        u = self._first_snapshot_meta.get("units", {})
        if "length_unit" in u:
            return Units(u.get("length_unit", "1"), u.get("mass_unit", "1"), u.get("time_unit", "1"))
        si = float(u.get("Unit length in cgs (U_L)", 1.0)) == 100.0 and float(u.get("Unit mass in cgs (U_M)", 1.0)) == 1000.0
        return Units("m", "kg", "s") if si else Units("1", "1", "1")

    @cached_property
    def scene(self) -> dict:
        """The resolved scene (scene.yaml), or {} when there is none."""
        path = self.dir / SCENE_YAML
        if not path.exists():
            return {}
        import yaml

        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise RenderError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
        return data if isinstance(data, dict) else {}

    @cached_property
    def dimension(self) -> int:
        """1, 2 or 3: the snapshot header's Dimension, else the scene's, else from the first frame."""
        dim = self._first_snapshot_meta.get("header", {}).get("Dimension")
        if dim is None:
            dim = self.scene.get("dimension") if isinstance(self.scene.get("dimension"), int) else None
        if dim is None and self.frames:
            pts = self.read_frame(0).points
            dim = 3 if np.any(pts[:, 2] != 0) else 2 if np.any(pts[:, 1] != 0) else 1
        if dim is None:
            raise RenderError(f"{self.dir}: no frames and no snapshots to render")
        return int(dim)


def _positions(coordinates, header) -> np.ndarray:
    """A snapshot's Coordinates in the simulator's frame, float64: SWIFT's box frame less
    Header/Shift (warpsph/io/snapshot.py); files without a Shift are in it already."""
    coords = np.asarray(coordinates, dtype=np.float64)
    if "Shift" not in header:
        return coords
    shift = np.asarray(header["Shift"], dtype=np.float64).reshape(-1)
    return coords - (shift[: coords.shape[1]] if coords.ndim == 2 else shift[0])


def _snapshot_time(path: Path) -> float:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            return float(_attr_scalar(f["Header"].attrs["Time"]))
    except (OSError, KeyError) as exc:
        raise RenderError(f"{path}: not a readable snapshot ({exc})") from None


def _read_snapshot_frame(path: Path, arrays) -> Frame:
    """A snapshot as a frame: positions (N, 3) in the run's frame (Coordinates - Header/Shift,
    padded with zeros below 3-D) and the datasets of SNAPSHOT_ARRAYS under their VTK names."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            header, part = f["Header"].attrs, f["PartType0"]
            time = float(_attr_scalar(header["Time"]))
            coords = _positions(part["Coordinates"][()], header)
            coords = coords.reshape(len(coords), -1)
            available = tuple(name for ds, name in SNAPSHOT_ARRAYS.items() if ds in part)
            out = {name: part[ds][()] for ds, name in SNAPSHOT_ARRAYS.items()
                   if ds in part and (arrays is None or name in arrays)}
    except (OSError, KeyError) as exc:  # a truncated file, a missing group or dataset
        raise RenderError(f"{path}: not a readable snapshot ({exc})") from None
    points = np.zeros((len(coords), 3))
    points[:, : min(3, coords.shape[1])] = coords[:, :3]
    return Frame(time, points, out, available)


def _check_complete(path: Path, index: int) -> None:
    """A frame file must exist and end with its closing tag (a run cut off mid-write, or a copy
    cut short, leaves a file without it)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, 2)
            f.seek(max(0, f.tell() - 64))
            tail = f.read()
    except OSError as exc:
        raise RenderError(f"{path}: frame {index} cannot be read ({exc.strerror or exc})") from None
    if b"</VTKFile>" not in tail:
        raise RenderError(f"{path}: frame {index} is truncated (no closing </VTKFile>); resume or rerun the run to rewrite it")
