"""Resource bounds checked before a run allocates or writes anything.

A scene can be valid key by key and still ask for more than the machine has, or for a run that
cannot finish: 10^12 particles, an output every 1e-12 of a t_end of 1e300, a fixed step of
1e-300. Each check here raises a SceneError (exit 2) that names the key, the estimate and the
limit; the figures are in docs/robustness.md.

Estimates (per particle, float64; float32 halves the arrays but not the bookkeeping):

* memory: ``BYTES_PER_PARTICLE`` covers the state, derivative and integrator stage rows (rk45
  keeps seven derivative rows of 7 values), neighbour-grid, gravity-tree and host-copy arrays;
  measured peaks (benchmarks/bench_memory.py): 1660 bytes (tube, rk45, 400 000 particles) and
  4748 bytes (planet, tree gravity, 100 000 particles, with the density pass's candidate list
  of 512 bytes), kernel modules included;
* disk: ``OUTPUT_BYTES_PER_PARTICLE`` per output (an HDF5 snapshot and a VTK frame with about a
  dozen values each) plus ``checkpoints.keep`` checkpoints of ``CHECKPOINT_BYTES_PER_PARTICLE``;
* steps: t_end over the largest step any explicit scheme here survives, ``STEP_STABILITY_LIMIT``
  times h / c (c the largest sound speed plus flow speed of the initial state); with individual
  time steps, t_end over the longest block the time bins allow (``check_time_bins``).
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

from warpsph.config.params import Params
from warpsph.errors import SceneError

#: Host and device memory one particle needs during a run, by dimension, about 1.3x the measured
#: peaks (module docstring) [bytes].
BYTES_PER_PARTICLE = {1: 2048, 3: 6144}
#: Disk one particle takes in one output (snapshot + frame) [bytes].
OUTPUT_BYTES_PER_PARTICLE = 200
#: Disk one particle takes in one checkpoint [bytes].
CHECKPOINT_BYTES_PER_PARTICLE = 160
#: Most outputs (frames/snapshots) of one run.
MAX_OUTPUTS = 100_000
#: Most points of one study.
MAX_STUDY_POINTS = 10_000
#: Largest stable step of the explicit integrators in units of h / c (rk4's limit is 2.8).
STEP_STABILITY_LIMIT = 4.0
#: The step size at t = 0 may grow this much during a run (rk45 starts with a small step).
DT_GROWTH = 100.0


def _gib(n_bytes: float) -> str:
    """A byte count in GiB, or MiB below 1 GiB."""
    return f"{n_bytes / 2**30:.3g} GiB" if n_bytes >= 2**30 else f"{n_bytes / 2**20:.3g} MiB"


def available_memory_bytes() -> int | None:
    """MemAvailable of /proc/meminfo, else physical memory (sysconf); None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def free_disk_bytes(folder: Path) -> int | None:
    """Free bytes of the file system that would hold ``folder`` (its nearest existing parent);
    None if unknown (a pseudo file system such as /proc reports a size of 0)."""
    folder = Path(folder).absolute()
    for candidate in (folder, *folder.parents):
        try:
            if not candidate.exists():
                continue
            usage = shutil.disk_usage(candidate)
        except OSError:  # a name too long, a folder that cannot be entered: the writes will say
            return None
        return usage.free if usage.total > 0 else None
    return None


def particle_count(params: Params) -> tuple[int, str]:
    """Particles a scene asks for (files counted as 0: their size bounds them) and the key."""
    return params.initial.particle_count()


def output_count(params: Params) -> float:
    """Outputs of a run: one at t = 0, one per output_interval, and one at t_end (a float: it
    may exceed any integer worth storing)."""
    return params.time.t_end / params.time.output_interval + 2.0


def check_scene(params: Params, out_dir=None) -> None:
    """Refuse a scene whose particles, outputs or steps exceed what can be done (SceneError)."""
    n, key = particle_count(params)
    memory = available_memory_bytes()
    per_particle = BYTES_PER_PARTICLE[params.dimension]
    need = n * per_particle
    if memory is not None and need > memory:
        raise SceneError(
            f"{key}: {n} particles need about {_gib(need)} of memory ({per_particle} bytes each); {_gib(memory)} is "
            "available"
        )
    outputs = output_count(params)
    time = params.time
    if outputs > MAX_OUTPUTS:
        raise SceneError(
            f"time.output_interval: {time.output_interval:g} gives about {outputs:.3g} outputs to time.t_end "
            f"{time.t_end:g}; at most {MAX_OUTPUTS}"
        )
    if out_dir is not None:
        per_output = OUTPUT_BYTES_PER_PARTICLE * (bool(params.output.vtk) + bool(params.output.snapshots)) / 2
        disk = n * (outputs * per_output + params.checkpoints.keep * CHECKPOINT_BYTES_PER_PARTICLE)
        free = free_disk_bytes(out_dir)
        if free is not None and disk > free:
            raise SceneError(
                f"time.output_interval: {outputs:.0f} outputs of {n} particles need about {_gib(disk)} of disk; "
                f"{_gib(free)} is free under {out_dir}"
            )
    _check_static_steps(params)


def _check_static_steps(params: Params) -> None:
    """Steps to t_end from the scene alone: a fixed dt, or a constant h in a tube."""
    t_end, max_steps = params.time.t_end, params.integrator.max_steps
    dt = params.integrator.dt
    if dt != "adaptive" and t_end / dt > max_steps:
        raise SceneError(
            f"integrator.dt: {dt:g} needs {t_end / dt:.3g} steps to time.t_end {t_end:g}; "
            f"integrator.max_steps is {max_steps}"
        )
    smoothing = params.hydro.smoothing
    if smoothing.mode != "constant" or smoothing.length is None:
        return
    c = params.initial.signal_speed(params.gas.gamma)  # None where the scene alone does not give it
    if c:
        dt_max = STEP_STABILITY_LIMIT * smoothing.length / c
        steps = t_end / dt_max
        if steps > max_steps:
            raise SceneError(
                f"hydro.smoothing.length: h = {smoothing.length:g} allows steps of at most about {dt_max:.3g} "
                f"({STEP_STABILITY_LIMIT:g} h/c, c = {c:.3g}): at least {steps:.3g} steps to time.t_end {t_end:g}; "
                f"integrator.max_steps is {max_steps}"
            )


def check_steps(what: str, t_end: float, dt_limit: float, max_steps: int) -> None:
    """Refuse a run whose step limit at the start, even grown DT_GROWTH-fold, needs more than
    ``max_steps`` steps to ``t_end`` (same units for both times)."""
    if not (dt_limit > 0.0 and math.isfinite(dt_limit)):
        return  # a non-finite limit is a numerical failure, reported by the time loop
    steps = t_end / (DT_GROWTH * dt_limit)
    if steps > max_steps:
        raise SceneError(
            f"integrator.max_steps: {what}: the step limit at the start is {dt_limit:.3g} (of t_end {t_end:.3g}); "
            f"even {DT_GROWTH:g} times larger that is {steps:.3g} steps, more than integrator.max_steps {max_steps}"
        )


def check_time_bins(t_end: float, dt_limit: float, bins: int, spare_bins: int, max_steps: int) -> None:
    """Individual time steps (timesteps.py): the time loop's steps are blocks of at most
    2^(bins - spare_bins) times the smallest step limit. Refuse a run that, with that limit at the
    start grown DT_GROWTH-fold, needs more than ``max_steps`` blocks to ``t_end``."""
    if not (dt_limit > 0.0 and math.isfinite(dt_limit)):
        return  # a non-finite limit is a numerical failure, reported by the time loop
    block = 2.0 ** (bins - spare_bins) * dt_limit
    blocks = t_end / (DT_GROWTH * block)
    if blocks > max_steps:
        raise SceneError(
            f"integrator.time_bins: {bins} bins give blocks of at most 2^{bins - spare_bins} x the smallest step "
            f"limit at t = 0 ({dt_limit:.3g}) = {block:.3g} (of t_end {t_end:.3g}); "
            f"even {DT_GROWTH:g} times larger that is {blocks:.3g} blocks, more than "
            f"integrator.max_steps {max_steps} (raise integrator.time_bins or integrator.max_steps)"
        )


def check_study_size(where: str, total: int) -> None:
    """Refuse a study of more than MAX_STUDY_POINTS points (grid products plus explicit points)."""
    if total > MAX_STUDY_POINTS:
        raise SceneError(f"{where}: {total:.3g} points; a study has at most {MAX_STUDY_POINTS}")
