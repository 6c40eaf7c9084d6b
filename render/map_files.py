"""Maps as data: OUT/maps/map_NNNNN.hdf5, one file per frame, written atomically.

Layout (NNNNN is the frame's index: in frames.pvd, else the snapshot's number)::

    /surface_density          (nx, ny) float32, mass per area [mass_unit/length_unit^2];
                              x (the first image axis) along the first array axis
    /x_edges, /y_edges        (nx + 1,), (ny + 1,) pixel edges along the two image axes [length_unit]
    /density                  instead, for a slice map: (nx, ny) density at slice_at (an attr)
    /mass_fraction_body<B>    (nx, ny) line-of-sight mass fraction of body B (runs with bodies)
    /mean_<array>             (nx, ny) mass-weighted line-of-sight mean of a frame array
    attrs: time [time_unit], projection_axis ('z': the x-y plane), image_axes ('x,y'),
           length_unit, mass_unit, time_unit, surface_density_unit, frame (the .vtp or snapshot it came from)
    /projection_<axis>/...    the same for each further panel (e.g. projection_y: the x-z plane)

Re-plot: ``with h5py.File(p) as f: plt.pcolormesh(f["x_edges"], f["y_edges"], f["surface_density"][:].T)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from render.errors import RenderError, writing
from render.maps import MapGrid

MAPS_DIR = "maps"


def map_path(out_dir, index: int) -> Path:
    return Path(out_dir) / MAPS_DIR / f"map_{index:05d}.hdf5"


def _write_panel(group, grid: MapGrid, sigma, layers: dict, units, time: float, frame: str, main_name: str) -> None:
    opts = dict(compression="gzip", compression_opts=1, shuffle=True)
    group.create_dataset(main_name, data=np.asarray(sigma, dtype=np.float32), **opts)
    group.create_dataset("x_edges", data=grid.x_edges)
    group.create_dataset("y_edges", data=grid.y_edges)
    for name, arr in layers.items():
        group.create_dataset(name, data=np.asarray(arr, dtype=np.float32), **opts)
    a = group.attrs
    a["time"] = float(time)
    a["projection_axis"] = grid.axis
    a["image_axes"] = ",".join(grid.axis_labels)
    a["length_unit"], a["mass_unit"], a["time_unit"] = units.length, units.mass, units.time
    a[f"{main_name}_unit"] = units.unit_of(main_name) or "1"
    a["frame"] = frame


def write_map(path: Path, time: float, panels: list, units, frame: str, slice_at: float | None = None) -> None:
    """``panels``: [(MapGrid, main map, {layer name: array})]; the first at the root. The main
    map is ``surface_density``, or ``density`` (a slice at ``slice_at`` along the line of sight)."""
    from warpsph.io.atomic import atomic_hdf5

    # built in memory and written as plain bytes (as the run's HDF5 files): a full disk or the
    # file-size limit is an OSError naming the file, not an HDF5 error deep inside h5py
    with writing(path), atomic_hdf5(path) as f:
        for k, (grid, sigma, layers) in enumerate(panels):
            group = f if k == 0 else f.create_group(f"projection_{grid.axis}")
            _write_panel(
                group, grid, sigma, layers, units, time, frame, "surface_density" if slice_at is None else "density"
            )
            if slice_at is not None:
                group.attrs["slice_at"] = float(slice_at)


class MapWriter:
    """Writes map files in one worker process, so that their compression overlaps the drawing
    (h5py holds the GIL while it compresses). At most ``queued`` maps wait; :meth:`close`
    waits for all and raises the first write error."""

    def __init__(self, queued: int = 3):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
        self.queued = queued
        self.pending = []

    def submit(self, *args, **kwargs) -> None:
        """``write_map(*args, **kwargs)`` in the worker."""
        self.pending.append(self.pool.submit(write_map, *args, **kwargs))
        while len(self.pending) > self.queued:
            self.pending.pop(0).result()

    def close(self) -> None:
        try:
            for f in self.pending:
                f.result()
        finally:
            self.pending = []
            self.pool.shutdown(wait=True, cancel_futures=True)


def read_map(path) -> dict:
    """The root panel of a map file: datasets as arrays, attrs as plain values."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            out = {k: f[k][()] for k in f if isinstance(f[k], h5py.Dataset)}
            out.update({k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()})
            out["panels"] = [k for k in f if isinstance(f[k], h5py.Group)]
    except (OSError, KeyError) as exc:
        raise RenderError(f"{path}: not a readable map file ({exc})") from None
    return out
