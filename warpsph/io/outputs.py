"""A run's output folder: frames, snapshots, diagnostics, resolved scene, summary.

    OUT/scene.yaml, OUT/summary.json, OUT/diagnostics.csv,
    OUT/frames.pvd + OUT/frames/frame_NNNNN.vtp, OUT/snapshots/snapshot_NNNNN.hdf5
Every file is written atomically; an existing non-empty folder is refused unless overwrite, and
then only a folder marked as a warpsph run, of which only warpsph's own files are removed
(io/run_folder.py).
The per-output files are made durable (fsync) in batches, by :meth:`OutputWriter.sync`: before
every checkpoint and before the summary, so that a checkpoint or a summary on disk vouches for
every output before it. The two index files that grow with every output (frames.pvd,
diagnostics.csv) are rewritten at the first output, then at most once per INDEX_INTERVAL_S of
wall time and at every sync: each is valid at any moment and lists only files that exist.
Replacing an existing file costs 1-3 ms on this machine's ext4 disk (it flushes the new
file's data before the rename), about as much as everything else an output writes.

The per-output formats (OUTPUT_FORMATS: VTK frames, HDF5 snapshots) are one class each, switched
on by their ``output.<name>`` key; the writer loops over the enabled ones. A new format is one
class here (open / reopen / write / write_index, its folder) and its key in the ``output``
section (scene.py, params.OutputParams).
"""

from __future__ import annotations

import csv
import io
import json
import math
import time as clock
from pathlib import Path

import numpy as np

from ..errors import OutputError
from .atomic import DeferredSync, atomic_write_text
from .lock import FolderLock
from .run_folder import (
    RENDER_OUTPUTS,
    RUN_LAYOUT,
    numbered_files,
    read_marker,
    remove_file,
    remove_outputs,
    remove_stale_temporaries,
    write_marker,
)
from .snapshot import SnapshotWriter

#: wall seconds between rewrites of frames.pvd and diagnostics.csv (see the module docstring)
INDEX_INTERVAL_S = 1.0


def check_output_dir(out_dir: Path, overwrite: bool) -> None:
    """Refuse (exit 2, nothing written) an output folder that is a link or a file, a non-empty one
    unless ``overwrite``, and with ``overwrite`` one that is not a marked warpsph run folder or
    holds a link where warpsph writes (io/run_folder.py)."""
    from .run_folder import check_new_folder

    check_new_folder(out_dir, RUN_LAYOUT, overwrite, "output folder")


class OutputFormat:
    """One per-output format: a numbered file per output in OUT/<folder>/, and optionally an
    index file over them. ``open`` starts a new run's, ``reopen`` continues a resumed run's
    after the outputs past its checkpoint were removed, ``write_index`` rewrites the index."""

    name = ""  # the output.<name> switch
    folder = ""

    def __init__(self, out_dir: Path, deferred: DeferredSync, *, units, dimension: int, scene_data: dict):
        self.out_dir = out_dir
        self.deferred = deferred

    def open(self) -> None:
        pass

    def reopen(self, t_checkpoint: float) -> None:
        pass

    def write(self, name: str, particles: dict, time: float, diagnostics: dict) -> Path:
        raise NotImplementedError

    def write_index(self) -> None:
        pass

    def files(self) -> list:
        """(number, path) of this format's numbered files in the folder, in order."""
        return numbered_files(self.out_dir / self.folder)


class VtkFrames(OutputFormat):
    """frames/frame_NNNNN.vtp (point clouds, io/vtk.py) and their collection frames.pvd."""

    name = "vtk"
    folder = "frames"

    def __init__(self, out_dir: Path, deferred: DeferredSync, **context):
        super().__init__(out_dir, deferred, **context)
        self.pvd = None

    def open(self) -> None:
        from .vtk import PvdWriter

        self.pvd = PvdWriter(self.out_dir / "frames.pvd", defer=self.deferred)

    def reopen(self, t_checkpoint: float) -> None:
        from .vtk import PvdWriter

        self.pvd = PvdWriter(self.out_dir / "frames.pvd", keep_existing=True, defer=self.deferred)
        self.pvd.truncate(t_checkpoint)

    def write(self, name: str, particles: dict, time: float, diagnostics: dict) -> Path:
        from .vtk import write_vtp

        frame = self.out_dir / self.folder / f"frame_{name}.vtp"
        point_data = {
            "density": particles["density"],
            "pressure": particles["pressure"],
            "internal_energy": particles["internal_energy"],
            "velocity": particles["velocities"],
            "mass": particles["masses"],
            "smoothing_length": particles["smoothing_length"],
            "particle_id": particles["particle_id"],
        }
        if particles.get("body") is not None:
            point_data["body"] = particles["body"]
        write_vtp(frame, particles["positions"], point_data, time, defer=self.deferred)
        self.pvd.add(time, frame, write=False)
        return frame

    def write_index(self) -> None:
        self.pvd.write()


class Snapshots(OutputFormat):
    """snapshots/snapshot_NNNNN.hdf5 (SWIFT's layout, io/snapshot.py), each recording the scene."""

    name = "snapshots"
    folder = "snapshots"

    def __init__(self, out_dir: Path, deferred: DeferredSync, *, units, dimension: int, scene_data: dict):
        super().__init__(out_dir, deferred, units=units, dimension=dimension, scene_data=scene_data)
        self.units = units
        self.dimension = dimension
        self.scene_data = scene_data
        self.writer = SnapshotWriter(deferred)

    def write(self, name: str, particles: dict, time: float, diagnostics: dict) -> Path:
        path = self.out_dir / self.folder / f"snapshot_{name}.hdf5"
        self.writer.write(path, particles, time, self.dimension, self.units, self.scene_data, diagnostics)
        return path


#: every per-output format, in the order an output writes them
OUTPUT_FORMATS: tuple[type[OutputFormat], ...] = (VtkFrames, Snapshots)


class OutputWriter:
    def __init__(self, out_dir, scene, params, units, dimension: int, overwrite: bool = False, resume=None):
        """``scene``: the resolved scene, written to OUT/scene.yaml and recorded in every snapshot;
        ``params`` (params.Params) its parameters. ``resume``: a Checkpoint whose run continues
        in ``out_dir``; outputs written after it (by the interrupted run) are dropped and written
        again."""
        self.out_dir = Path(out_dir)
        self.scene = scene
        self.units = units
        self.index = 0
        self.rows: list[dict] = []
        self.last_snapshot: Path | None = None
        self.deferred = DeferredSync()
        context = {"units": units, "dimension": dimension, "scene_data": scene.data}
        self.all_formats = [cls(self.out_dir, self.deferred, **context) for cls in OUTPUT_FORMATS]
        self.formats = [f for f in self.all_formats if getattr(params.output, f.name)]
        self.csv_lines: list[str] = []  # diagnostics.csv, one formatted line per row
        self.index_written_at: float | None = None  # wall clock of the last index rewrite
        self.index_stale = False  # outputs written since
        self.lock = None  # a new folder's FolderLock; a resumed run's caller holds its own
        if resume is not None:
            self._reopen(resume)
            return
        check_output_dir(self.out_dir, overwrite)
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:  # read-only file system, no permission: an output that cannot be written
            raise OutputError(f"cannot create the output folder {self.out_dir}: {exc.strerror or exc}") from None
        self.lock = FolderLock(self.out_dir)
        write_marker(self.out_dir, "run")  # before any output: the folder is a run's
        if overwrite:
            remove_outputs(self.out_dir, RUN_LAYOUT)  # warpsph's own names only, temporaries included
        for fmt in self.formats:
            fmt.open()
        atomic_write_text(self.out_dir / "scene.yaml", scene.to_yaml())

    def _reopen(self, ckpt) -> None:
        """Continue an interrupted run's folder from checkpoint ``ckpt`` (the caller holds its lock
        and has checked the folder: io/run_folder.py check_resume_folder)."""
        if read_marker(self.out_dir) is None:  # a run folder from before the marker
            write_marker(self.out_dir, "run")
        remove_stale_temporaries(self.out_dir)
        remove_outputs(self.out_dir, RENDER_OUTPUTS)  # they show the run before the checkpoint
        if (self.out_dir / "scene.yaml").read_text() != self.scene.to_yaml():  # resumed with --set
            atomic_write_text(self.out_dir / "scene.yaml", self.scene.to_yaml())
        self.index = ckpt.output_index
        self.rows = list(ckpt.records)
        for fmt in self.all_formats:  # the outputs after the checkpoint: written again
            for number, path in fmt.files():
                if number >= self.index:
                    remove_file(path)
        snaps = numbered_files(self.out_dir / Snapshots.folder)
        self.last_snapshot = snaps[-1][1] if snaps else None
        for fmt in self.formats:
            fmt.reopen(ckpt.time * self.units.time)
        if self.rows:
            self._write_csv()
        remove_file(self.out_dir / "summary.json")

    def write(self, particles: dict, time: float, diagnostics: dict) -> None:
        """One output: a file per enabled format + a diagnostics row; all in scene units."""
        name = f"{self.index:05d}"
        for fmt in self.formats:
            path = fmt.write(name, particles, time, diagnostics)
            if isinstance(fmt, Snapshots):
                self.last_snapshot = path
        self.rows.append({"time": time, **diagnostics})
        self.index += 1
        self.index_stale = True
        if self.index_written_at is None or clock.perf_counter() - self.index_written_at >= INDEX_INTERVAL_S:
            self._write_index()

    def _write_index(self) -> None:
        """Rewrite the formats' index files (frames.pvd) and diagnostics.csv with every output so far."""
        for fmt in self.formats:
            fmt.write_index()
        self._write_csv()
        self.index_written_at = clock.perf_counter()
        self.index_stale = False

    def _write_csv(self) -> None:
        """Rewrite diagnostics.csv whole (atomically); the rows formatted before are kept."""
        fields = list(self.rows[0].keys())
        if not self.csv_lines:
            self.csv_lines.append(_csv_line(fields))
        for row in self.rows[len(self.csv_lines) - 1 :]:
            self.csv_lines.append(_csv_line([_csv_value(row.get(k, "")) for k in fields]))
        atomic_write_text(self.out_dir / "diagnostics.csv", "".join(self.csv_lines), self.deferred)

    def sync(self) -> None:
        """Bring the index files up to date and make every output written so far durable
        (see the module docstring)."""
        if self.index_stale:
            self._write_index()
        self.deferred.sync()

    def write_checkpoint(self, ckpt, keep: int):
        """Sync the outputs, then write checkpoint ``ckpt`` (io/checkpoint.py); returns its path."""
        from .checkpoint import write_checkpoint

        self.sync()
        return write_checkpoint(self.out_dir / "checkpoints", ckpt, keep)

    def write_summary(self, summary: dict) -> None:
        self.sync()
        atomic_write_text(self.out_dir / "summary.json", json.dumps(_plain(summary), indent=2, allow_nan=False) + "\n")


def _csv_value(value):
    return f"{value:.12e}" if isinstance(value, float) else value


def _csv_line(values) -> str:
    """One CSV record as csv.writer writes it (quoting where needed, \\r\\n ended)."""
    buffer = io.StringIO()
    csv.writer(buffer).writerow(values)
    return buffer.getvalue()


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no inf or NaN: null (the run's status and error say why)
    return value
