"""Checkpoints: everything a run needs to continue bit for bit, in one HDF5 file each; made from
and restored into a Simulation (make_checkpoint, restore_checkpoint).

    OUT/checkpoints/checkpoint_SSSSSSSSS.hdf5   (S = step number)
      /Run        attrs: format, scene (resolved YAML), time, step, dt_next, next_output,
                  output_index, integrator, evaluations, rejected_steps, grid_dims, grid_cell,
                  elapsed_stepping_s, records (diagnostics rows so far, JSON)
      /State      Y (N x 7 state rows), F (derivative rows), SmoothingLengths, Masses,
                  ParticleIDs [, BodyIDs]  -- internal units, the run's own precision
      /State/Extra  per-particle arrays of optional physics (e.g. ViscosityAlpha of a viscosity
                  switch); absent when the scene has none

Written atomically (temporary file, fsync, rename) so that a crash mid-write leaves the previous
checkpoint intact; old ones are pruned to the newest ``keep`` (warpsph's exact names only). ``latest_valid`` skips files that
cannot be read (a truncated or foreign file) and takes the newest good one.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SceneError
from .atomic import atomic_hdf5
from .run_folder import numbered_files, remove_file

FORMAT = "warpsph-checkpoint-1"
PATTERN = "checkpoint_*.hdf5"


@dataclass
class Checkpoint:
    scene_yaml: str
    time: float
    step: int
    dt_next: float
    next_output: int
    output_index: int
    integrator: str
    evaluations: int
    rejected_steps: int
    grid_dims: tuple
    grid_cell: float
    elapsed_stepping_s: float
    records: list
    Y: np.ndarray
    F: np.ndarray
    smoothing_length: np.ndarray
    masses: np.ndarray
    particle_id: np.ndarray
    body: np.ndarray | None
    path: Path | None = None
    extra: dict = None  # name -> per-particle array (ForceModel.extra_state)


def write_checkpoint(folder, ckpt: Checkpoint, keep: int) -> Path:
    """Write ``ckpt`` atomically into ``folder``; keep only the newest ``keep`` checkpoints."""
    folder = Path(folder)
    path = folder / f"checkpoint_{ckpt.step:09d}.hdf5"
    with atomic_hdf5(path, track_order=True) as f:
        run = f.create_group("Run")
        run.attrs["format"] = FORMAT
        run.attrs["scene"] = ckpt.scene_yaml
        for key in ("time", "dt_next", "grid_cell", "elapsed_stepping_s"):
            run.attrs[key] = float(getattr(ckpt, key))
        for key in ("step", "next_output", "output_index", "evaluations", "rejected_steps"):
            run.attrs[key] = int(getattr(ckpt, key))
        run.attrs["integrator"] = ckpt.integrator
        run.attrs["grid_dims"] = np.asarray(ckpt.grid_dims, dtype=np.int64)
        run.attrs["records"] = json.dumps(ckpt.records)
        state = f.create_group("State")
        _dataset(state, "Y", ckpt.Y)
        _dataset(state, "F", ckpt.F)
        _dataset(state, "SmoothingLengths", ckpt.smoothing_length)
        _dataset(state, "Masses", ckpt.masses)
        _dataset(state, "ParticleIDs", ckpt.particle_id)
        if ckpt.body is not None:
            _dataset(state, "BodyIDs", ckpt.body)
        if ckpt.extra:
            extra = state.create_group("Extra")
            for name, values in ckpt.extra.items():
                _dataset(extra, name, values)
    # prune: only regular files of exact checkpoint names, lowest step first (io/run_folder.py),
    # never the one just written (a resume from an older checkpoint writes below a newer, bad one)
    others = [old for _, old in numbered_files(folder) if old != path]
    for old in others[: max(0, len(others) - (keep - 1))]:
        remove_file(old)
    return path


def _dataset(group, name, data):
    # no modification times in the file: identical runs give identical files
    group.create_dataset(name, data=np.asarray(data), track_times=False)


def read_checkpoint(path) -> Checkpoint:
    """Read one checkpoint; a bad file raises SceneError naming the file and what is wrong."""
    import h5py

    path = Path(path)
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise SceneError(f"{path}: not a readable HDF5 checkpoint (truncated?)") from None
    with f:
        if "Run" not in f or f["Run"].attrs.get("format") != FORMAT:
            raise SceneError(f"{path}: not a warpsph checkpoint ({FORMAT})")
        run, state = f["Run"], f["State"]
        try:
            ckpt = Checkpoint(
                scene_yaml=str(run.attrs["scene"]),
                time=float(run.attrs["time"]),
                step=int(run.attrs["step"]),
                dt_next=float(run.attrs["dt_next"]),
                next_output=int(run.attrs["next_output"]),
                output_index=int(run.attrs["output_index"]),
                integrator=str(run.attrs["integrator"]),
                evaluations=int(run.attrs["evaluations"]),
                rejected_steps=int(run.attrs["rejected_steps"]),
                grid_dims=tuple(int(d) for d in run.attrs["grid_dims"]),
                grid_cell=float(run.attrs["grid_cell"]),
                elapsed_stepping_s=float(run.attrs["elapsed_stepping_s"]),
                records=json.loads(run.attrs["records"]),
                Y=state["Y"][...],
                F=state["F"][...],
                smoothing_length=state["SmoothingLengths"][...],
                masses=state["Masses"][...],
                particle_id=state["ParticleIDs"][...],
                body=state["BodyIDs"][...] if "BodyIDs" in state else None,
                path=path,
                extra={name: state["Extra"][name][...] for name in state["Extra"]} if "Extra" in state else {},
            )
        except (KeyError, OSError, ValueError) as exc:
            raise SceneError(f"{path}: incomplete checkpoint ({exc.__class__.__name__}: {exc})") from None
    if not (np.all(np.isfinite(ckpt.Y)) and np.all(np.isfinite(ckpt.F))):
        raise SceneError(f"{path}: checkpoint holds non-finite state")
    return ckpt


def latest_valid(folder) -> Checkpoint:
    """The newest readable checkpoint in ``folder`` (older ones are tried if the newest is bad)."""
    folder = Path(folder)
    candidates = sorted(folder.glob(PATTERN), reverse=True)
    if not candidates:
        raise SceneError(f"{folder}: no checkpoint to resume from")
    problems = []
    for path in candidates:
        try:
            return read_checkpoint(path)
        except SceneError as exc:
            problems.append(str(exc))
    raise SceneError(f"{folder}: no readable checkpoint ({problems[0]})")


def make_checkpoint(sim, t: float, step: int, next_output: int, output_index: int, records: list, elapsed: float) -> Checkpoint:
    """The checkpoint of a running Simulation at internal time ``t`` after ``step`` steps."""
    integ, st, model = sim.integrator, sim.state, sim.model
    return Checkpoint(
        scene_yaml=sim.scene.to_yaml(),
        time=t,
        step=step,
        dt_next=float(integ.dt_next),
        next_output=next_output,
        output_index=output_index,
        integrator=integ.name,
        evaluations=integ.evaluations,
        rejected_steps=getattr(integ, "rejected_steps", 0),
        grid_dims=tuple(model.grid.dims),
        grid_cell=float(model.grid.cell_size),
        elapsed_stepping_s=elapsed,
        records=records,
        Y=st.Y.numpy(),
        F=st.F.numpy(),
        smoothing_length=st.smoothing_length.numpy(),
        masses=st.mass.numpy(),
        particle_id=st.particle_id,
        body=st.body,
        extra={name: values.numpy() for name, values in {**model.extra_state(), **integ.checkpoint_state()}.items()},
    )


def restore_checkpoint(sim, ckpt: Checkpoint) -> None:
    """Put a checkpoint's state into a freshly built Simulation of the same scene."""
    st, integ, model = sim.state, sim.integrator, sim.model
    if ckpt.Y.shape != tuple(st.Y.shape) or ckpt.integrator != integ.name:
        raise SceneError(f"{ckpt.path}: does not match the scene (particles {ckpt.Y.shape[0]} vs {st.count}, integrator {ckpt.integrator} vs {integ.name})")
    st.Y.assign(ckpt.Y.astype(st.numpy_type))
    st.F.assign(ckpt.F.astype(st.numpy_type))
    st.smoothing_length.assign(ckpt.smoothing_length.astype(st.numpy_type))
    st.mass.assign(ckpt.masses.astype(st.numpy_type))
    for name, values in {**model.extra_state(), **integ.checkpoint_state()}.items():
        if name not in (ckpt.extra or {}):
            raise SceneError(f"{ckpt.path}: does not match the scene (no {name} in the checkpoint)")
        values.assign(ckpt.extra[name].astype(st.numpy_type))
    model.grid.restore(ckpt.grid_dims, ckpt.grid_cell)
    model.grid_arrays()
    model.reducer.max(st.smoothing_length, "h_max")
    integ.dt_next = ckpt.dt_next
    integ.evaluations = ckpt.evaluations
    if hasattr(integ, "rejected_steps"):
        integ.rejected_steps = ckpt.rejected_steps
