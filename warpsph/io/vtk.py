"""VTK XML frames for ParaView / pyvista: ``.vtp`` point clouds and a ``.pvd`` time collection.

Written with numpy and the standard library only (the simulator never imports VTK).

* :func:`write_vtp` writes one frame as VTK XML PolyData: the particles are the points, one
  vertex cell each, with raw little-endian appended data (``header_type="UInt64"``) and a
  FieldData array ``TimeValue`` holding the simulated time.
* :class:`PvdWriter` keeps a ``.pvd`` collection of frames, rewritten whole and atomically after
  every :meth:`PvdWriter.add`, so it is valid at any moment of a run (or after a crash).
* :func:`read_pvd` lists ``(time, frame path)`` from a ``.pvd``.

All files are written atomically (:mod:`warpsph.io.atomic`): a crash mid-write keeps the
previous file.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from warpsph.io.atomic import DeferredSync, atomic_write_bytes, atomic_write_text

__all__ = ["write_vtp", "PvdWriter", "read_pvd"]

# numpy dtype -> VTK XML type name. Arrays are written in their own type (no conversion),
# except bool, which VTK has no type for and is written as UInt8.
_VTK_TYPES = {
    np.dtype(np.int8): "Int8",
    np.dtype(np.uint8): "UInt8",
    np.dtype(np.int16): "Int16",
    np.dtype(np.uint16): "UInt16",
    np.dtype(np.int32): "Int32",
    np.dtype(np.uint32): "UInt32",
    np.dtype(np.int64): "Int64",
    np.dtype(np.uint64): "UInt64",
    np.dtype(np.float32): "Float32",
    np.dtype(np.float64): "Float64",
}

_HEADER = np.dtype("<u8")  # header_type="UInt64": byte count before each appended block


def quoteattr(text: str) -> str:
    """``text`` escaped and quoted as an XML attribute value, as xml.sax.saxutils.quoteattr
    does (that module imports urllib, ssl and http.client: 15 ms of a 400-particle run)."""
    text = text.replace("&", "&amp;").replace(">", "&gt;").replace("<", "&lt;")
    text = text.replace("\n", "&#10;").replace("\r", "&#13;").replace("\t", "&#9;")
    if '"' not in text:
        return f'"{text}"'
    if "'" not in text:
        return f"'{text}'"
    return '"{}"'.format(text.replace('"', "&quot;"))


def _as_vtk_array(name: str, values, n_points: int | None) -> tuple[np.ndarray, int, str]:
    """Return (little-endian contiguous 2-D array, components, VTK type) or raise ValueError."""
    arr = np.asarray(values)
    if arr.dtype == np.bool_:
        arr = arr.astype(np.uint8)
    dtype = arr.dtype.newbyteorder("=")
    if dtype not in _VTK_TYPES:
        allowed = ", ".join(sorted({str(d) for d in _VTK_TYPES} | {"bool"}))
        raise ValueError(f"array {name!r}: dtype {arr.dtype} is not supported (allowed: {allowed})")
    if arr.ndim == 1:
        arr = arr.reshape(-1, 1)
    elif arr.ndim != 2 or arr.shape[1] < 1:
        raise ValueError(f"array {name!r}: shape {arr.shape} must be (N,) or (N, k)")
    if n_points is not None and arr.shape[0] != n_points:
        raise ValueError(f"array {name!r}: has {arr.shape[0]} rows, expected {n_points} (one per point)")
    arr = np.ascontiguousarray(arr, dtype=dtype.newbyteorder("<"))
    return arr, arr.shape[1], _VTK_TYPES[dtype]


def _positions(positions) -> np.ndarray:
    """(N, d) with d in 1..3 -> (N, 3), missing coordinates zero; the dtype is kept if float."""
    pos = np.asarray(positions)
    if pos.ndim == 1:
        pos = pos.reshape(-1, 1)
    if pos.ndim != 2 or not 1 <= pos.shape[1] <= 3:
        raise ValueError(f"positions: shape {pos.shape} must be (N, 3) (or (N, 1), (N, 2), padded with zeros)")
    if pos.dtype not in (np.float32, np.float64):
        pos = pos.astype(np.float64)
    if pos.shape[1] < 3:
        pos = np.concatenate([pos, np.zeros((pos.shape[0], 3 - pos.shape[1]), dtype=pos.dtype)], axis=1)
    return pos


def write_vtp(
    path, positions, point_data: Mapping[str, np.ndarray], time: float, defer: DeferredSync | None = None
) -> None:
    """Write particles as a VTK XML PolyData file (``.vtp``), atomically.

    Parameters
    ----------
    path : output file name (``.vtp``); its folder is created if missing.
    positions : (N, 3) float array (or (N, 1) / (N, 2), padded with zero coordinates).
    point_data : name -> (N,) or (N, k) array; float32/float64/int8..int64/uint8..uint64 are
        written in their own type, bool as UInt8.
    time : simulated time, stored as the FieldData array ``TimeValue`` (Float64).
    defer : leave the file's fsync to ``defer.sync()`` (io/atomic.py).
    """
    pos = _positions(positions)
    n = pos.shape[0]
    time = float(time)
    if not math.isfinite(time):
        raise ValueError(f"time must be finite, got {time}")

    blocks: list[np.ndarray] = []
    offset = 0

    def add_block(arr: np.ndarray) -> int:
        nonlocal offset
        start = offset
        blocks.append(arr)
        offset += _HEADER.itemsize + arr.nbytes
        return start

    def data_array(name: str | None, arr: np.ndarray, ncomp: int, vtype: str, indent: str) -> str:
        name_attr = f" Name={quoteattr(name)}" if name is not None else ""
        return (
            f'{indent}<DataArray type="{vtype}"{name_attr} NumberOfComponents="{ncomp}" '
            f'format="appended" offset="{add_block(arr)}"/>\n'
        )

    lines = [
        '<?xml version="1.0"?>\n',
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n',
        "  <PolyData>\n",
        "    <FieldData>\n",
        f'      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="appended" '
        f'offset="{add_block(np.array([time], dtype="<f8"))}"/>\n',
        "    </FieldData>\n",
        f'    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" '
        f'NumberOfStrips="0" NumberOfPolys="0">\n',
        "      <PointData>\n",
    ]
    for name, values in point_data.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"point_data keys must be non-empty strings, got {name!r}")
        arr, ncomp, vtype = _as_vtk_array(name, values, n)
        lines.append(data_array(name, arr, ncomp, vtype, "        "))
    lines.append("      </PointData>\n")

    pos_arr, _, pos_type = _as_vtk_array("positions", pos, n)
    lines += ["      <Points>\n", data_array(None, pos_arr, 3, pos_type, "        "), "      </Points>\n"]

    # One vertex cell per point: connectivity 0..N-1, offsets 1..N.
    idx_dtype = np.dtype("<i4") if n < 2**31 - 1 else np.dtype("<i8")
    idx_type = "Int32" if idx_dtype.itemsize == 4 else "Int64"
    lines += [
        "      <Verts>\n",
        data_array("connectivity", np.arange(n, dtype=idx_dtype), 1, idx_type, "        "),
        data_array("offsets", np.arange(1, n + 1, dtype=idx_dtype), 1, idx_type, "        "),
        "      </Verts>\n",
        "    </Piece>\n",
        "  </PolyData>\n",
        '  <AppendedData encoding="raw">\n',
        "   _",
    ]
    parts = ["".join(lines).encode("utf-8")]
    for arr in blocks:
        parts.append(np.array([arr.nbytes], dtype=_HEADER).tobytes())
        parts.append(arr.tobytes())
    parts.append(b"\n  </AppendedData>\n</VTKFile>\n")
    atomic_write_bytes(path, b"".join(parts), defer)  # one write of the whole file


def _format_time(t: float) -> str:
    return repr(float(t))  # shortest string that round-trips


class PvdWriter:
    """A ``.pvd`` collection of frames, valid after every :meth:`add`.

    ``PvdWriter(path)`` starts an empty collection (an existing file is replaced at the first
    :meth:`add`); ``PvdWriter(path, keep_existing=True)`` continues the entries of an existing
    file (for a resumed run; see :meth:`truncate`).
    """

    def __init__(self, pvd_path, *, keep_existing: bool = False, defer: DeferredSync | None = None):
        self.path = Path(pvd_path)
        self.defer = defer
        self._entries: list[tuple[float, str]] = []
        if keep_existing and self.path.exists():
            root = self.path.parent.resolve()
            self._entries = [(t, Path(os.path.relpath(p, root)).as_posix()) for t, p in read_pvd(self.path)]

    @property
    def entries(self) -> list[tuple[float, str]]:
        """(time, file relative to the .pvd folder) for every frame, in the order added."""
        return list(self._entries)

    def add(self, time: float, frame_path, write: bool = True) -> None:
        """Add a frame at ``time`` and rewrite the ``.pvd`` atomically (later, with
        ``write=False``: by :meth:`write`).

        ``frame_path`` is an ordinary path (absolute, or relative to the current directory);
        it is stored relative to the ``.pvd`` folder, with forward slashes.
        """
        time = float(time)
        if not math.isfinite(time):
            raise ValueError(f"time must be finite, got {time}")
        # absolute, not resolved: resolving every folder of the path costs a system call each
        rel = Path(os.path.relpath(os.path.abspath(frame_path), os.path.abspath(self.path.parent))).as_posix()
        self._entries.append((time, rel))
        if write:
            self.write()

    def truncate(self, after_time: float) -> None:
        """Drop the entries with time > ``after_time`` (resuming from an earlier snapshot)."""
        self._entries = [(t, f) for t, f in self._entries if t <= after_time]
        self.write()

    def write(self) -> None:
        """Rewrite the ``.pvd`` (atomically) with every entry added so far."""
        body = "".join(
            f'    <DataSet timestep="{_format_time(t)}" group="" part="0" file={quoteattr(f)}/>\n'
            for t, f in self._entries
        )
        atomic_write_text(
            self.path,
            '<?xml version="1.0"?>\n'
            '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            "  <Collection>\n" + body + "  </Collection>\n</VTKFile>\n",
            self.defer,
        )


def read_pvd(pvd_path) -> list[tuple[float, Path]]:
    """Return ``(time, frame path)`` for every DataSet of a ``.pvd``, sorted by time (stable).

    Frame paths are resolved against the ``.pvd`` folder. Raises FileNotFoundError if the file
    is missing and ValueError if it is not a readable collection.
    """
    import xml.etree.ElementTree as ET

    pvd_path = Path(pvd_path)
    try:
        root = ET.parse(pvd_path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"{pvd_path}: not a valid .pvd file ({exc})") from None
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        raise ValueError(f"{pvd_path}: not a VTK Collection file")
    out: list[tuple[float, Path]] = []
    for ds in root.iter("DataSet"):
        file = ds.get("file")
        if not file:
            raise ValueError(f"{pvd_path}: a DataSet has no 'file' attribute")
        try:
            t = float(ds.get("timestep", "0"))
        except ValueError:
            raise ValueError(f"{pvd_path}: DataSet {file!r} has a non-numeric timestep") from None
        out.append((t, pvd_path.parent / file))
    out.sort(key=lambda e: e[0])
    return out
