"""A run's output folder: frames, snapshots, diagnostics, resolved scene, summary.

    OUT/scene.yaml, OUT/summary.json, OUT/diagnostics.csv,
    OUT/frames.pvd + OUT/frames/frame_NNNNN.vtp, OUT/snapshots/snapshot_NNNNN.hdf5
Every file is written atomically; an existing non-empty folder is refused unless overwrite.
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
from pathlib import Path

import numpy as np

from ..errors import OutputError, SceneError
from .atomic import atomic_write_text, remove_stale_temporaries
from .lock import FolderLock
from .snapshot import write_snapshot


def check_output_dir(out_dir: Path, overwrite: bool) -> None:
    """Refuse an existing non-empty output folder (exit 2) unless ``overwrite``; nothing written."""
    if out_dir.exists() and not out_dir.is_dir():
        raise SceneError(f"{out_dir}: exists and is not a folder")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not overwrite:
        raise SceneError(f"{out_dir}: output folder exists and is not empty (choose another --out or pass --overwrite)")


class OutputWriter:
    def __init__(self, out_dir, scene, units, dimension: int, overwrite: bool = False, resume=None):
        """``resume``: a Checkpoint whose run continues in ``out_dir``; outputs written after it
        (by the interrupted run) are dropped and written again."""
        self.out_dir = Path(out_dir)
        self.scene = scene
        self.units = units
        self.dimension = dimension
        self.write_vtk = scene["output"]["vtk"]
        self.write_snapshots = scene["output"]["snapshots"]
        self.index = 0
        self.rows: list[dict] = []
        self.last_snapshot: Path | None = None
        self.pvd = None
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
        if overwrite:
            for child in ("frames", "snapshots", "checkpoints", "stills"):
                shutil.rmtree(self.out_dir / child, ignore_errors=True)
            for child in ("frames.pvd", "summary.json", "diagnostics.csv", "diagnostics.png", "scene.yaml"):
                (self.out_dir / child).unlink(missing_ok=True)
            remove_stale_temporaries(self.out_dir)
        if self.write_vtk:
            from .vtk import PvdWriter

            self.pvd = PvdWriter(self.out_dir / "frames.pvd")
        atomic_write_text(self.out_dir / "scene.yaml", scene.to_yaml())

    def _reopen(self, ckpt) -> None:
        """Continue an interrupted run's folder from checkpoint ``ckpt`` (the caller holds its lock)."""
        remove_stale_temporaries(self.out_dir)
        if (self.out_dir / "scene.yaml").read_text() != self.scene.to_yaml():  # resumed with --set
            atomic_write_text(self.out_dir / "scene.yaml", self.scene.to_yaml())
        self.index = ckpt.output_index
        self.rows = list(ckpt.records)
        t_ck = ckpt.time * self.units.time
        for folder, pattern in (("frames", "frame_*.vtp"), ("snapshots", "snapshot_*.hdf5")):
            for path in sorted((self.out_dir / folder).glob(pattern)):
                if int(path.stem.split("_")[-1]) >= self.index:
                    path.unlink()
        snaps = sorted((self.out_dir / "snapshots").glob("snapshot_*.hdf5"))
        self.last_snapshot = snaps[-1] if snaps else None
        if self.write_vtk:
            from .vtk import PvdWriter

            self.pvd = PvdWriter(self.out_dir / "frames.pvd", keep_existing=True)
            self.pvd.truncate(t_ck)
        if self.rows:
            self._write_csv()
        (self.out_dir / "summary.json").unlink(missing_ok=True)

    def write(self, particles: dict, time: float, diagnostics: dict) -> None:
        """One output: frame + snapshot + a diagnostics row; all in scene units."""
        name = f"{self.index:05d}"
        if self.write_vtk:
            from .vtk import write_vtp

            frame = self.out_dir / "frames" / f"frame_{name}.vtp"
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
            write_vtp(frame, particles["positions"], point_data, time)
            self.pvd.add(time, frame)
        if self.write_snapshots:
            path = self.out_dir / "snapshots" / f"snapshot_{name}.hdf5"
            write_snapshot(path, particles, time, self.dimension, self.units, self.scene.data, diagnostics)
            self.last_snapshot = path
        self.rows.append({"time": time, **diagnostics})
        self._write_csv()
        self.index += 1

    def _write_csv(self) -> None:
        buffer = io.StringIO()
        fields = list(self.rows[0].keys())
        writer = csv.DictWriter(buffer, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for row in self.rows:
            writer.writerow({k: (f"{v:.12e}" if isinstance(v, float) else v) for k, v in row.items()})
        atomic_write_text(self.out_dir / "diagnostics.csv", buffer.getvalue())

    def write_summary(self, summary: dict) -> None:
        atomic_write_text(self.out_dir / "summary.json", json.dumps(_plain(summary), indent=2, allow_nan=False) + "\n")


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
