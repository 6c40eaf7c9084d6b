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

import math
import os
import re
from contextlib import contextmanager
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


@contextmanager
def _checked(path: Path):
    """A snapshot opened for checked reading (warpsph/io/hdf5_checks.py: no links out of the
    file, types, shapes and sizes before reading); its refusals become RenderErrors."""
    from warpsph.errors import SceneError
    from warpsph.io.hdf5_checks import CheckedFile

    try:
        with CheckedFile(path, what="snapshot") as checked:
            if checked.group("/Header", required=False) is None or checked.group("/PartType0", required=False) is None:
                raise SceneError(f"{path}: not a snapshot (expected groups /Header and /PartType0)")
            yield checked
    except SceneError as exc:
        raise RenderError(str(exc)) from None


def _header(checked, group: str = "/Header") -> dict:
    """Every attribute of ``group`` (numbers, short arrays, strings), as first values."""
    names = list(checked.group(group).attrs.keys())
    if len(names) > 256:
        raise checked.fail(group, f"{len(names)} attributes; at most 256")
    return {name: _attr_scalar(checked.attribute(group, name, "fius", max_values=64, max_bytes=4096)) for name in names}


def _time(checked) -> float:
    from warpsph.io.hdf5_checks import check_number

    time = checked.attribute("/Header", "Time", "fiu")
    check_number(checked, "/Header/@Time", float(time))
    return float(time)


#: Value rules of the snapshot datasets a frame uses (as warpsph's read_snapshot checks them).
_RULES = {"Masses": "positive", "SmoothingLengths": "positive", "InternalEnergies": "nonnegative"}


def _particle_datasets(checked, names) -> tuple[np.ndarray, dict]:
    """Coordinates (N,) or (N, 1..3), N >= 1, and the /PartType0 datasets ``names`` that exist,
    each (N,) or (N, k), numeric and finite (masses and h > 0, energies >= 0)."""
    from warpsph.io.hdf5_checks import check_values

    coords = checked.dataset("/PartType0/Coordinates", "f", ((None,), (None, 1), (None, 2), (None, 3)))
    n = coords.shape[0]
    if n == 0:
        raise checked.fail("/PartType0/Coordinates", "no particles; nothing to render")
    planned = {}
    for name in names:
        ds = checked.dataset(f"/PartType0/{name}", "fiu", ((n,), (n, None)), required=False)
        if ds is not None:
            planned[name] = ds
    coordinates = checked.read(coords)
    check_values(checked, "/PartType0/Coordinates", coordinates)
    out = {}
    for name, ds in planned.items():
        out[name] = checked.read(ds)
        check_values(checked, f"/PartType0/{name}", out[name], _RULES.get(name))
    return coordinates, out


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
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)  # VTK has no getter: left off afterwards
    vtkObject.GlobalWarningDisplayOff()
    logging.disable(logging.CRITICAL)  # pyvista logs VTK's errors on the root logger
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mesh = pv.read(path)
    except Exception as exc:  # VTK raises various types for a bad file
        raise RenderError(
            f"{path}: cannot be read ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
        ) from None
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
        _check_frame_size(path)
        mesh = _read_vtk_quietly(pv, path)
        names = mesh.point_data.keys()
        points = np.asarray(mesh.points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
            raise RenderError(
                f"{path}: frame {index} holds no particles (points of shape {points.shape}); nothing to render"
            )
        data = {name: np.asarray(mesh.point_data[name]) for name in names if arrays is None or name in arrays}
        for name, values in data.items():
            if values.shape[:1] != (len(points),):
                raise RenderError(
                    f"{path}: point array {name!r} has shape {values.shape}; expected one value per point "
                    f"({len(points)})"
                )
        return Frame(float(time), points, data, tuple(names))

    # --- snapshots ----------------------------------------------------------------------------
    @cached_property
    def snapshots(self) -> list[Path]:
        return sorted((self.dir / "snapshots").glob("snapshot_*.hdf5"), key=_number)

    def read_snapshot(self, index: int = -1) -> dict:
        """Header attrs and PartType0 datasets of a snapshot, as ``{'Time':..., 'Coordinates':...}``."""
        if not self.snapshots:
            raise RenderError(f"{self.dir}: no snapshots/snapshot_*.hdf5")
        path = self.snapshots[index]
        with _checked(path) as checked:
            out = _header(checked)
            out["Time"] = _time(checked)
            coordinates, arrays = _particle_datasets(
                checked, [n for n in checked.members("/PartType0") if n != "Coordinates"]
            )
            out.update(arrays)
            out["Coordinates"] = _positions(coordinates, _shift(checked))
        out["path"] = path
        return out

    @cached_property
    def _first_snapshot_meta(self) -> dict:
        if not self.snapshots:
            return {}
        with _checked(self.snapshots[0]) as checked:
            header = _header(checked)
            units = (
                {k: _attr_str(v) for k, v in _header(checked, "/Units").items()}
                if checked.group("/Units", required=False)
                else {}
            )
        for key, value in units.items():
            if key.startswith("Unit ") and not _positive_number(value):
                raise RenderError(f"{self.snapshots[0]}: /Units/@{key}: {value!r}; a unit is a finite number > 0")
        return {"header": header, "units": units}

    # --- metadata -----------------------------------------------------------------------------
    @cached_property
    def units(self) -> Units:
        """Units from the first snapshot's /Units: SI when its cgs factors are those of m, kg and s
        (or, in the earlier layout, its length_unit names); dimensionless otherwise."""
        u = self._first_snapshot_meta.get("units", {})
        if "length_unit" in u:
            return Units(u.get("length_unit", "1"), u.get("mass_unit", "1"), u.get("time_unit", "1"))
        si = (
            float(u.get("Unit length in cgs (U_L)", 1.0)) == 100.0
            and float(u.get("Unit mass in cgs (U_M)", 1.0)) == 1000.0
        )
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


def _shift(checked) -> np.ndarray | None:
    """Header/Shift (3 finite numbers), or None for files of the earlier layout without one."""
    from warpsph.io.hdf5_checks import check_values

    shift = checked.attribute("/Header", "Shift", "fiu", max_values=3, required=False)
    if shift is not None:
        shift = np.asarray(shift, dtype=np.float64).reshape(-1)
        check_values(checked, "/Header/@Shift", shift)
        if len(shift) != 3:
            raise checked.fail("/Header/@Shift", f"{len(shift)} values; expected 3")
    return shift


def _positive_number(value) -> bool:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return False
    return math.isfinite(number) and number > 0


def _positions(coordinates, shift) -> np.ndarray:
    """A snapshot's Coordinates in the simulator's frame, float64: SWIFT's box frame less
    Header/Shift (warpsph/io/snapshot.py); files without a Shift (None) are in it already."""
    coords = np.asarray(coordinates, dtype=np.float64)
    if shift is None:
        return coords
    return coords - (shift[: coords.shape[1]] if coords.ndim == 2 else shift[0])


def _snapshot_time(path: Path) -> float:
    with _checked(path) as checked:
        return _time(checked)


def _read_snapshot_frame(path: Path, arrays) -> Frame:
    """A snapshot as a frame: positions (N, 3) in the run's frame (Coordinates - Header/Shift,
    padded with zeros below 3-D) and the datasets of SNAPSHOT_ARRAYS under their VTK names."""
    with _checked(path) as checked:
        time = _time(checked)
        present = set(checked.members("/PartType0"))
        available = tuple(name for ds, name in SNAPSHOT_ARRAYS.items() if ds in present)
        wanted = [ds for ds, name in SNAPSHOT_ARRAYS.items() if ds in present and (arrays is None or name in arrays)]
        coordinates, values = _particle_datasets(checked, wanted)
        coords = _positions(coordinates, _shift(checked))
        coords = coords.reshape(len(coords), -1)
        out = {SNAPSHOT_ARRAYS[ds]: data for ds, data in values.items()}
    points = np.zeros((len(coords), 3))
    points[:, : min(3, coords.shape[1])] = coords[:, :3]
    return Frame(time, points, out, available)


def _check_frame_size(path: Path) -> None:
    """A frame larger than the memory available cannot be read (VTK holds the whole file and
    its arrays): refused before reading."""
    from warpsph.config.preflight import available_memory_bytes

    size, limit = os.stat(path).st_size, available_memory_bytes()
    if limit is not None and size > limit:
        raise RenderError(
            f"{path}: {size / 2**30:.3g} GiB, more than the {limit / 2**30:.3g} GiB of memory available; "
            "refused before reading"
        )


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
        raise RenderError(
            f"{path}: frame {index} is truncated (no closing </VTKFile>); resume or rerun the run to rewrite it"
        )
