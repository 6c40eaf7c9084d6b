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
checkpoint intact; old ones are pruned to the newest ``keep`` (warpsph's exact names only). Reading checks every
attribute and dataset (io/hdf5_checks.py; docs/robustness.md, "What is validated on read"). ``latest_valid``
skips files that are not readable warpsph checkpoints (a truncated or foreign file) and takes the
newest good one, but refuses a warpsph checkpoint whose contents break a rule.
"""

from __future__ import annotations

import bisect
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from warpsph.config.preflight import MAX_OUTPUTS
from warpsph.config.yaml_safe import short
from warpsph.model.state import COLUMNS as STATE_COLUMNS
from warpsph.model.state import ENERGY

from ..errors import SceneError
from .atomic import atomic_hdf5
from .hdf5_checks import CheckedFile, check_number, check_values
from .run_folder import numbered_files, remove_file

FORMAT = "warpsph-checkpoint-1"
PATTERN = "checkpoint_*.hdf5"


class NotACheckpoint(SceneError):
    """A file in the checkpoints folder that is not a readable warpsph checkpoint at all."""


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
    extra: dict = None  # name -> per-particle array (ForceModel.fields.checkpoint_arrays)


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


#: Longest stored scene [bytes]: scene files are at most yaml_safe.MAX_FILE_BYTES (1 MiB); the
#: resolved scene adds the defaults (about 4 KiB).
MAX_SCENE_BYTES = 4 << 20
#: Longest diagnostics table (``records``) [bytes]: a row is about 400 bytes (under 1 KiB with a
#: planet's body radii); 4 KiB per row for the most outputs a run may have.
MAX_RECORDS_BYTES = 4096 * (MAX_OUTPUTS + 2)
#: Grid cells a checkpoint may declare: neighbours.py caps a grid at 2^24 cells (at 4 per
#: particle below that); a periodic tube has about one cell per particle.
MAX_GRID_CELLS = 1 << 24
MAX_GRID_CELLS_PER_PARTICLE = 8

# (dataset, dtype kinds, columns or None for one value per particle, value rule, what the rule means)
_STATE = (
    ("Y", "f", STATE_COLUMNS, None, ""),
    ("F", "f", STATE_COLUMNS, None, ""),
    ("SmoothingLengths", "f", None, "positive", "smoothing lengths must be positive"),
    ("Masses", "f", None, "positive", "masses must be positive"),
    ("ParticleIDs", "iu", None, "nonnegative", "particle IDs are >= 0"),
)


def read_checkpoint(path) -> Checkpoint:
    """Read one checkpoint and check every attribute and dataset (hdf5_checks.py); a file that
    is not a warpsph checkpoint raises NotACheckpoint, one that is but holds anything outside
    the rules (docs/robustness.md, "What is validated on read") raises SceneError; both name
    the file and the dataset or attribute."""
    path = Path(path)
    try:
        checked = CheckedFile(path, what="checkpoint").__enter__()
    except SceneError as exc:
        raise NotACheckpoint(str(exc)) from None
    with checked:
        run = checked.group("/Run", required=False)
        fmt = checked.attribute("/Run", "format", "s", required=False, max_bytes=64) if run is not None else None
        if fmt != FORMAT:
            raise NotACheckpoint(f"{path}: not a warpsph checkpoint ({FORMAT})")
        scalars = _run_attributes(checked)
        arrays = _state_arrays(checked)
    n = len(arrays["masses"])
    cells = math.prod(scalars["grid_dims"])
    if cells > max(MAX_GRID_CELLS, MAX_GRID_CELLS_PER_PARTICLE * n):
        raise checked.fail(
            "/Run/@grid_dims",
            f"{list(scalars['grid_dims'])}: {cells} cells for {n} particles; "
            f"at most {max(MAX_GRID_CELLS, MAX_GRID_CELLS_PER_PARTICLE * n)}",
        )
    return Checkpoint(**scalars, **arrays, path=path)


def _run_attributes(checked: CheckedFile) -> dict:
    """The /Run attributes of a checkpoint, each of its type and range."""

    def number(name, kinds, low=None, low_open=False, what=""):
        value = checked.attribute("/Run", name, kinds)
        check_number(checked, f"/Run/@{name}", value, low, low_open, what)
        return value

    out = {
        "scene_yaml": checked.attribute("/Run", "scene", "s", max_bytes=MAX_SCENE_BYTES),
        "time": number("time", "f", 0.0, what="the time of a run is >= 0"),
        "step": number("step", "iu", 0, what="a step count"),
        "dt_next": number("dt_next", "f", 0.0, low_open=True, what="a time step"),
        "next_output": number("next_output", "iu", 0, what="an output index"),
        "output_index": number("output_index", "iu", 1, what="the output at t = 0 is written first"),
        "integrator": checked.attribute("/Run", "integrator", "s", max_bytes=64),
        "evaluations": number("evaluations", "iu", 0, what="a count"),
        "rejected_steps": number("rejected_steps", "iu", 0, what="a count"),
        "grid_cell": number("grid_cell", "f", 0.0, low_open=True, what="a cell size"),
        "elapsed_stepping_s": number("elapsed_stepping_s", "f", 0.0, what="a wall time"),
    }
    dims = checked.attribute("/Run", "grid_dims", "iu", max_values=3)
    if len(dims) != 3 or not all(int(d) >= 1 for d in dims):
        raise checked.fail("/Run/@grid_dims", f"{[int(d) for d in dims]}; expected 3 cell counts, each >= 1")
    out["grid_dims"] = tuple(int(d) for d in dims)
    out["records"] = _records(
        checked, checked.attribute("/Run", "records", "s", max_bytes=MAX_RECORDS_BYTES), out["output_index"]
    )
    return out


def _records(checked: CheckedFile, text: str, outputs: int) -> list:
    """The diagnostics rows: a JSON list of one {name: finite number} per output written."""
    where = "/Run/@records"
    try:
        rows = json.loads(text)
    except RecursionError:
        raise checked.fail(where, "JSON nested too deeply; expected a list of {name: number} rows") from None
    except ValueError as exc:
        raise checked.fail(where, f"not valid JSON ({str(exc)[:80]})") from None
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise checked.fail(where, "expected a JSON list of {name: number} rows, one per output")
    for i, row in enumerate(rows):
        for key, value in row.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise checked.fail(where, f"row {i}: {short(key)} is {short(value)}; every value is a finite number")
    if len(rows) != outputs:
        raise checked.fail(
            where, f"{len(rows)} rows, but /Run/@output_index says {outputs} outputs were written (one row each)"
        )
    return rows


def _state_arrays(checked: CheckedFile) -> dict:
    """The /State datasets: shapes against the particle count N of Y, finite values in range."""
    checked.group("/State")
    y = checked.dataset("/State/Y", "f", (None, STATE_COLUMNS))
    n = y.shape[0]
    if n < 1:
        raise checked.fail("/State/Y", "no particles; a checkpoint holds at least one")
    planned = {"Y": y}
    for name, kinds, cols, _, _ in _STATE[1:]:
        planned[name] = checked.dataset(f"/State/{name}", kinds, (n,) if cols is None else (n, cols))
    body = checked.dataset("/State/BodyIDs", "iu", (n,), required=False)
    extra = {}
    if checked.group("/State/Extra", required=False) is not None:
        for name in checked.members("/State/Extra"):
            extra[name] = checked.dataset(f"/State/Extra/{name}", "f", ((n,), (n, None)))
    values = {}
    for name, _, _, rule, what in _STATE:
        values[name] = checked.read(planned[name])
        check_values(checked, f"/State/{name}", values[name], rule, what)
    if np.any(values["Y"][:, ENERGY] < 0):
        bad = int(np.count_nonzero(values["Y"][:, ENERGY] < 0))
        raise checked.fail("/State/Y", f"{bad} internal energies (column {ENERGY}) are negative; they must be >= 0")
    if body is not None:
        body = checked.read(body)
        if not np.all((body == 0) | (body == 1)):
            raise checked.fail("/State/BodyIDs", "values other than 0 and 1; a particle starts in body 0 or 1")
    for name in list(extra):
        extra[name] = checked.read(extra[name])
        check_values(checked, f"/State/Extra/{name}", extra[name])
    return {
        "Y": values["Y"],
        "F": values["F"],
        "smoothing_length": values["SmoothingLengths"],
        "masses": values["Masses"],
        "particle_id": values["ParticleIDs"],
        "body": body,
        "extra": extra,
    }


def latest_valid(folder) -> Checkpoint:
    """The newest checkpoint in ``folder``. A file that is not a readable warpsph checkpoint (a
    truncated or foreign file, e.g. a copy cut short) is skipped and the next older one tried; a
    warpsph checkpoint whose contents break a rule is refused (SceneError naming it): falling
    back to an older state without a word would hide that the run's files were changed."""
    folder = Path(folder)
    candidates = sorted(folder.glob(PATTERN), reverse=True)
    if not candidates:
        raise SceneError(f"{folder}: no checkpoint to resume from")
    problems = []
    for path in candidates:
        try:
            return read_checkpoint(path)
        except NotACheckpoint as exc:
            problems.append(str(exc))
    raise SceneError(f"{folder}: no readable checkpoint ({problems[0]})")


def make_checkpoint(
    sim, t: float, step: int, next_output: int, output_index: int, records: list, elapsed: float
) -> Checkpoint:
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
        extra={name: values.numpy() for name, values in model.fields.checkpoint_arrays().items()},
    )


def restore_checkpoint(sim, ckpt: Checkpoint) -> None:
    """Put a checkpoint's state into a freshly built Simulation of the same scene."""
    st, integ, model = sim.state, sim.integrator, sim.model
    if ckpt.Y.shape != tuple(st.Y.shape) or ckpt.integrator != integ.name:
        raise SceneError(
            f"{ckpt.path}: does not match the scene (particles {ckpt.Y.shape[0]} vs {st.count}, "
            f"integrator {ckpt.integrator} vs {integ.name})"
        )
    _check_dimension(ckpt, sim.dimension)
    st.Y.assign(ckpt.Y.astype(st.numpy_type))
    st.F.assign(ckpt.F.astype(st.numpy_type))
    st.smoothing_length.assign(ckpt.smoothing_length.astype(st.numpy_type))
    st.mass.assign(ckpt.masses.astype(st.numpy_type))
    for name, values in model.fields.checkpoint_arrays().items():
        if name not in (ckpt.extra or {}):
            raise SceneError(f"{ckpt.path}: does not match the scene (no {name} in the checkpoint)")
        if ckpt.extra[name].shape != tuple(values.shape):
            raise SceneError(
                f"{ckpt.path}: /State/Extra/{name}: shape {ckpt.extra[name].shape}; "
                f"the scene needs {tuple(values.shape)}"
            )
        values.assign(ckpt.extra[name].astype(st.numpy_type))
    model.grid.restore(ckpt.grid_dims, ckpt.grid_cell)
    model.grid_arrays()
    model.reducer.max(st.smoothing_length, "h_max")
    integ.dt_next = ckpt.dt_next
    integ.evaluations = ckpt.evaluations
    if hasattr(integ, "rejected_steps"):
        integ.rejected_steps = ckpt.rejected_steps


def _check_dimension(ckpt: Checkpoint, dimension: int) -> None:
    """In a run of fewer than 3 dimensions the unused position and velocity columns of Y and F
    stay 0 (the kernels never write them); a checkpoint with other values there was changed."""
    unused = [c for c in range(3) if c >= dimension]
    columns = unused + [3 + c for c in unused]
    for name, rows in (("Y", ckpt.Y), ("F", ckpt.F)):
        if columns and np.any(rows[:, columns] != 0):
            raise SceneError(
                f"{ckpt.path}: /State/{name}: non-zero values in columns {columns}, "
                f"unused in a {dimension}-D run (must be 0)"
            )


def check_next_output(ckpt: Checkpoint, output_times: list, scale: float) -> None:
    """``next_output`` must be the index of the first output time after the checkpoint's time
    (a larger one would end the resumed run early with outputs missing; ``scale``: internal
    time unit in scene units, for the message). At an output time that output may be written
    or not yet; the final checkpoint of a run whose t_end is no output time of the longer run
    now resumed counts that extra output too (run.py resumes from the first output time after
    the checkpoint's time)."""
    k, t = ckpt.next_output, ckpt.time
    done = bisect.bisect_right(output_times, t * (1 + 1e-9))  # output times up to the checkpoint's
    at_output_time = done > 0 and output_times[done - 1] >= t * (1 - 1e-9)
    allowed = {done, done - 1} if at_output_time else {done, done + 1}  # that output written or not yet
    if k not in allowed or not 0 <= k <= len(output_times):
        raise SceneError(
            f"{ckpt.path}: /Run/@next_output: {k} is not the next of the {len(output_times)} output times "
            f"after the checkpoint's time {t * scale:g}"
        )
