"""Running a scene: set-up, the time loop, outputs, the final comparison and the summary.

The library entry point is :func:`run`; the command line (cli.py) calls it too.
"""

from __future__ import annotations

import bisect
import math
import sys
import time as clock
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import warp as wp

from warpsph.config.params import CheckpointParams, IntegratorParams, Params
from warpsph.config.scene import Scene
from warpsph.integrate.choice import make_integrator
from warpsph.integrate.stepper import Stepper
from warpsph.model.force_model import ForceModel
from warpsph.model.state import ParticleState
from warpsph.verify import diagnostics
from warpsph.verify.registry import verify

from .errors import Interrupted, NumericalError, OutputError, SceneError
from .initial import build_initial
from .io.checkpoint import check_next_output, latest_valid, make_checkpoint, restore_checkpoint


class UnstableTimeStepWarning(UserWarning):
    """A fixed time step above the Courant limit (but below the refusal threshold)."""


@dataclass
class RunResult:
    """What a run leaves: the summary dict, the final particles (scene units), the output folder."""

    summary: dict
    final: dict
    out_dir: Path | None = None
    diagnostics: list = field(default_factory=list)


class Simulation:
    """One scene on one device: state, force model, integrator, outputs.

    ``params`` (built from ``scene`` where not given) is what the set-up reads; the scene itself
    is kept for what records it (a checkpoint's scene.yaml)."""

    def __init__(self, scene: Scene, device: str | None = None, params: Params | None = None):
        self.scene = scene
        self.params = params = params or Params.from_scene(scene)
        self.device = device or params.scene.device
        try:
            wp.get_device(self.device)
        except (ValueError, RuntimeError, KeyError):
            raise SceneError(
                f"scene.device: device '{self.device}' is not available "
                f"(have: {', '.join(d.alias for d in wp.get_devices())})"
            ) from None
        # planets are relaxed (or read from the cache) on this run's device
        self.setup = build_initial(params, self.device)
        self.units = self.setup.units
        self.dimension = params.dimension
        self.state = ParticleState(self.setup.particles, self.dimension, params.scene.precision, self.device)
        self.model = ForceModel(params, self.state, internal=self.setup.internal, units=self.units)
        self.integrator = make_integrator(self.model, params)
        self.integrator.t_scale = self.t_end = params.time.t_end / self.units.time

    # ------------------------------------------------------------------ host views

    def host_particles(self) -> dict:
        """Current particles in scene units (host copy)."""
        p = self.state.host()
        u = self.units
        p["positions"] *= u.length
        p["velocities"] *= u.velocity
        p["internal_energy"] *= u.specific_energy
        p["masses"] *= u.mass
        p["smoothing_length"] *= u.length
        p["density"] *= u.density
        p["pressure"] *= u.pressure
        return p

    def diagnostics_now(self, particles: dict) -> dict:
        # the terms' energies: self-gravity's potential energy (0 without gravity)
        out = diagnostics.conserved(particles, self.model.term_energy() * self.units.energy)
        out.update(diagnostics.body_radii(particles))
        return out


def run(
    scene: Scene,
    out_dir=None,
    device: str | None = None,
    progress: bool = False,
    overwrite: bool = False,
    should_stop: Callable[[], str | None] | None = None,
    resume_from=None,
) -> RunResult:
    """Run ``scene`` to its t_end. ``out_dir=None`` writes nothing (library use, benchmarks).

    ``should_stop`` is polled after every step; when it returns a reason (e.g. "SIGINT") the run
    writes a checkpoint, notes the interruption in summary.json and raises Interrupted.
    ``resume_from`` (a Checkpoint, see :func:`resume`) continues a run in its own folder.

    Raises SceneError (bad input, before anything is written), NumericalError (the run met a
    non-finite state: the message names step, time and quantity; outputs so far are kept),
    OutputError (a file could not be written) or Interrupted.
    """
    held = []  # the output folder's lock (io/lock.py), released however the run ends
    try:
        return _run(scene, out_dir, device, progress, overwrite, should_stop, resume_from, held)
    finally:
        for lock in held:
            lock.release()


def _run(scene, out_dir, device, progress, overwrite, should_stop, resume_from, held: list) -> RunResult:
    """The body of :func:`run`; the lock of a new output folder is appended to ``held``."""
    t_wall0 = clock.perf_counter()
    from warpsph.config.preflight import check_scene, check_steps, check_time_bins

    params = Params.from_scene(scene)
    check_scene(params, out_dir)  # memory, disk, outputs and steps, before any set-up
    if out_dir is not None and resume_from is None:
        from .io.outputs import check_output_dir

        check_output_dir(Path(out_dir), overwrite)  # refuse before any set-up work (relaxation)
    sim = Simulation(scene, device, params)
    integ, units = sim.integrator, sim.units
    cfg = params.integrator
    fixed_dt = None if cfg.dt == "adaptive" else cfg.dt / units.time
    if resume_from is None:
        scalars = integ.start()
        if fixed_dt is not None:
            _check_fixed_dt(cfg, integ, fixed_dt, scalars["dt"], units)
        else:
            if cfg.individual:
                check_time_bins(sim.t_end, scalars["dt"], cfg.time_bins, integ.SPARE_BINS, cfg.max_steps)
            else:
                check_steps("the Courant and force limits at t = 0", sim.t_end, scalars["dt"], cfg.max_steps)
    else:
        # a checkpoint at t_end itself (the final one, of a run whose summary could not be
        # written) is resumed too: the run only writes what it still owes, the summary
        if resume_from.time > sim.t_end * (1 + 1e-12):
            raise SceneError(
                f"time.t_end: {params.time.t_end:g} is not after the checkpoint's "
                f"time {resume_from.time * units.time:g} ({resume_from.path})"
            )
        restore_checkpoint(sim, resume_from)
    wp.synchronize_device(sim.device)
    t_startup = clock.perf_counter() - t_wall0

    t_end = sim.t_end
    interval = params.time.output_interval / units.time
    n_outputs = int(math.floor(t_end / interval + 1e-9))
    output_times = [k * interval for k in range(1, n_outputs + 1)]
    if not output_times or output_times[-1] < t_end * (1 - 1e-12):
        output_times.append(t_end)
    if resume_from is not None:
        check_next_output(resume_from, output_times, units.time)  # before anything is written

    writer = None
    if out_dir is not None:
        from .io.outputs import OutputWriter

        try:
            writer = OutputWriter(out_dir, scene, params, units, sim.dimension, overwrite=overwrite, resume=resume_from)
        except OSError as exc:
            raise OutputError(f"cannot write {exc.filename or out_dir}: {exc.strerror or exc}; no checkpoint") from None
        if writer.lock is not None:
            held.append(writer.lock)

    records = [] if resume_from is None else list(resume_from.records)

    def output(t, step=None):
        step = stepper.step if step is None else step  # None: called by the stepper
        particles = sim.host_particles()
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported just below
            diag = sim.diagnostics_now(particles)
        bad = [name for name, value in diag.items() if isinstance(value, float) and not math.isfinite(value)]
        if bad:  # e.g. a kinetic energy beyond the float range: the run cannot be trusted
            raise NumericalError(
                f"step {step}, t = {t * units.time:.6g}: {bad[0]} is {diag[bad[0]]!r} (diagnostics "
                f"non-finite: {', '.join(bad)})"
            )
        records.append({"time": t * units.time, **diag})
        if writer is not None:
            _guard_io(writer, lambda: writer.write(particles, t * units.time, diag))

    first_output_s = 0.0  # the output at t = 0, before the loop
    if resume_from is None:
        t, step, k_out = 0.0, 0, 0
    else:
        # the next output is the first output time after the checkpoint's: the same as its
        # next_output, except after a final checkpoint at a t_end that was no output time
        t, step, k_out = resume_from.time, resume_from.step, bisect.bisect_right(output_times, resume_from.time)
    stepping_before = 0.0 if resume_from is None else resume_from.elapsed_stepping_s

    bar = None
    on_step = None
    if progress:
        from .progress import progress_bar

        bar = progress_bar(float(params.time.t_end), t * units.time, sys.stderr)

        def on_step(t, dt_taken):
            bar.set_postfix_str(f"step {stepper.step} dt {dt_taken * units.time:.3g}", refresh=False)
            bar.update(min(t * units.time, bar.total) - bar.n)  # redraws at most every 0.1 s

    def checkpoint():
        if writer is None:
            return None
        elapsed = stepping_before + stepper.stepping_seconds()
        ckpt = make_checkpoint(sim, stepper.t, stepper.step, stepper.next_target, writer.index, records, elapsed)
        return _guard_io(writer, lambda: writer.write_checkpoint(ckpt, params.checkpoints.keep))

    stepper = Stepper(
        integ,
        output_times,
        fixed_dt=fixed_dt,
        max_steps=cfg.max_steps,
        on_step=on_step,
        on_output=output,
        on_checkpoint=CheckpointSchedule(params.checkpoints, units, t, checkpoint),
        should_stop=should_stop,
        t=t,
        step=step,
        next_target=k_out,
        units=units,
    )
    try:
        if resume_from is None:
            wall = clock.perf_counter()
            output(0.0, 0)
            first_output_s = clock.perf_counter() - wall
        reason = stepper.run()
    except NumericalError as exc:
        if bar is not None:
            bar.close()
        kept = f"; last good snapshot: {writer.last_snapshot}" if writer is not None and writer.last_snapshot else ""
        message = f"numerical failure at {exc}{kept}"
        if writer is not None:
            _guard_io(
                writer,
                lambda: writer.write_summary(
                    {"status": "failed", "error": message, "steps": stepper.step, "t": stepper.t * units.time}
                ),
            )
        raise NumericalError(message) from None
    t, step = stepper.t, stepper.step
    if reason:
        path = checkpoint()
        if bar is not None:
            bar.close()
        message = f"interrupted by {reason} at step {step}, t = {t * units.time:.6g}"
        if path is not None:
            message += f"; checkpoint {path}; continue with --resume {writer.out_dir}"
            _guard_io(
                writer,
                lambda: writer.write_summary(
                    {
                        "status": "interrupted",
                        "reason": reason,
                        "note": message,
                        "steps": step,
                        "t": t * units.time,
                        "checkpoint": str(path),
                    }
                ),
            )
        raise Interrupted(message, reason)
    t_stepping = stepping_before + stepper.stepping_seconds()
    t_startup += stepper.first_step_seconds
    if bar is not None:
        bar.close()
    # every finished run can be continued (--resume OUT --set time.t_end=LATER): a checkpoint of
    # the final state, after the last output and before summary.json (which vouches for it)
    wall = clock.perf_counter()
    final_checkpoint = checkpoint()
    final_checkpoint_s = clock.perf_counter() - wall

    final = sim.host_particles()
    n = sim.state.count
    timed_steps = step - (1 if resume_from is None else 2)
    summary = {
        "status": "completed",
        "scene": params.scene.name,
        "device": sim.device,
        "precision": params.scene.precision,
        "integrator": integ.name,
        "particles": n,
        "steps": step,
        "rhs_evaluations": integ.evaluations,
        "t_end": t * units.time,
        "wall_time_s": {
            "startup": t_startup,
            "stepping": t_stepping,
            "output": first_output_s + stepper.output_seconds,
            "final_checkpoint": final_checkpoint_s,
            "total": clock.perf_counter() - t_wall0,
        },
        "particle_updates_per_s": n * timed_steps / t_stepping if t_stepping > 0 and timed_steps > 0 else None,
        "cost_per_particle_step_s": t_stepping / (n * timed_steps) if timed_steps > 0 else None,
    }
    if final_checkpoint is not None:
        summary["checkpoint"] = final_checkpoint.relative_to(writer.out_dir).as_posix()  # the same in a moved folder
    if resume_from is not None:
        summary["resumed_from"] = str(resume_from.path)
    if hasattr(integ, "rejected_steps"):
        summary["rejected_steps"] = integ.rejected_steps
    if hasattr(integ, "particle_evaluations"):  # individual time steps (since this process started)
        summary["substeps"] = integ.substeps
        summary["force_evaluations_per_particle"] = integ.particle_evaluations / n
        if sim.model.gravity is not None:
            summary["gravity_evaluations_per_particle"] = integ.gravity_evaluations / n
    summary.update(verify(params, final, t * units.time, records))
    if records:
        first, last = records[0], records[-1]
        scale = max(abs(first["total_energy"]), 1e-300)
        summary["relative_energy_change"] = (last["total_energy"] - first["total_energy"]) / scale
        if abs(first.get("gravitational_energy", 0.0)) > 0:
            # the measure of the README and diagnostics.png: largest |E - E_0| / |E_grav,0|
            summary["energy_error_over_grav"] = max(
                abs(r["total_energy"] - first["total_energy"]) for r in records
            ) / abs(first["gravitational_energy"])
    if writer is not None:
        _guard_io(writer, lambda: writer.write_summary(summary))
        if sim.model.gravity is not None and records:
            from .plots import plot_diagnostics

            _guard_io(
                writer, lambda: plot_diagnostics(records, writer.out_dir / "diagnostics.png", title=params.scene.name)
            )
    return RunResult(
        summary=summary, final=final, out_dir=None if writer is None else writer.out_dir, diagnostics=records
    )


def _check_fixed_dt(cfg: IntegratorParams, integ, fixed_dt, limit, units) -> None:
    """Refuse a fixed dt beyond what the integrator survives; warn above the Courant limit."""
    if fixed_dt > integ.stability_multiple * limit and not cfg.allow_unstable_dt:
        raise SceneError(
            f"integrator.dt: {cfg.dt:g} is {fixed_dt / limit:.1f}x the Courant limit {limit * units.time:.3g} "
            f"at t = 0, beyond what {integ.name} survives ({integ.stability_multiple:g}x); "
            "use a smaller dt, dt: adaptive, or integrator.allow_unstable_dt: true"
        )
    if fixed_dt > limit:
        warnings.warn(
            f"integrator.dt = {cfg.dt:g} exceeds the Courant limit {limit * units.time:.3g} at t = 0 "
            f"({fixed_dt / limit:.1f}x)",
            UnstableTimeStepWarning,
            stacklevel=4,  # the caller of run()
        )


class CheckpointSchedule:
    """Checkpoint hook of a run: writes through ``write`` when the scene's checkpoints.interval
    (simulated time) or checkpoints.wall_interval (wall seconds) has passed."""

    def __init__(self, config: CheckpointParams, units, t: float, write: Callable[[], object]):
        self.write = write
        self.interval = None if config.interval is None else config.interval / units.time
        self.wall_interval = config.wall_interval
        self.next_t = None if self.interval is None else (math.floor(t / self.interval + 1e-9) + 1) * self.interval
        self.last_wall = clock.perf_counter()

    def __call__(self, t: float) -> None:
        due = self.next_t is not None and t >= self.next_t * (1 - 1e-12)
        if self.wall_interval is not None and clock.perf_counter() - self.last_wall >= self.wall_interval:
            due = True
        if due:
            self.write()
            self.last_wall = clock.perf_counter()
            if self.next_t is not None:
                self.next_t = (math.floor(t / self.interval + 1e-9) + 1) * self.interval


def _guard_io(writer, action):
    """Run a write; an OSError (full disk, read-only folder) becomes an OutputError naming the
    path and the last complete checkpoint, which stays readable."""
    try:
        return action()
    except OSError as exc:
        where = exc.filename or writer.out_dir
        ckpts = sorted((writer.out_dir / "checkpoints").glob("checkpoint_*.hdf5"))
        kept = f"; last complete snapshot: {writer.last_snapshot}" if writer.last_snapshot else ""
        kept += f"; last complete checkpoint: {ckpts[-1]}" if ckpts else "; no checkpoint"
        raise OutputError(f"cannot write {where}: {exc.strerror or exc}{kept}") from None


def resume(
    out_dir, device: str | None = None, progress: bool = False, should_stop=None, overrides: dict | None = None
) -> RunResult:
    """Continue the run in ``out_dir`` from its newest valid checkpoint.

    The folder is locked first (a second resume of it is refused). ``overrides`` may change only
    the keys of :data:`warpsph.config.resume_rules.RESUME_KEYS` (e.g. a later ``time.t_end``)."""
    from warpsph.config.resume_rules import resumable_scene

    from .io.lock import FolderLock

    out_dir = Path(out_dir)
    try:
        found = out_dir.is_dir()
    except OSError as exc:  # a name too long, a parent folder that cannot be entered
        raise SceneError(f"{out_dir}: cannot be read as a run folder to resume ({exc.strerror})") from None
    if not found:
        raise SceneError(f"{out_dir}: no such run folder to resume")
    from .io.run_folder import check_resume_folder

    check_resume_folder(out_dir)  # no link where the run reads or writes (docs/robustness.md)
    lock = FolderLock(out_dir)
    try:
        _check_resumable(out_dir, overrides or {})
        ckpt = latest_valid(out_dir / "checkpoints")
        scene = resumable_scene(out_dir, ckpt, overrides or {})
        return run(scene, out_dir=out_dir, device=device, progress=progress, should_stop=should_stop, resume_from=ckpt)
    finally:
        lock.release()


def _check_resumable(out_dir: Path, overrides: dict) -> None:
    """Refuse, in one line saying how to go on, a completed run resumed without a later t_end
    and a folder without any checkpoint (a run killed, e.g. by SIGKILL or a power cut, before
    its first). Such a folder is not resumed from its last snapshot: a snapshot lacks what a
    bitwise continuation needs (derivative rows, integrator and time-bin state, the step size)."""
    from .io.checkpoint import PATTERN

    status = _summary_status(out_dir / "summary.json")
    if status == "completed" and "time.t_end" not in overrides:
        raise SceneError(
            f"{out_dir}: the run is complete; to continue it to a later time: "
            f"python -m warpsph --resume {out_dir} --set time.t_end=LATER"
        )
    if not any((out_dir / "checkpoints").glob(PATTERN)):
        how = (
            "it completed before warpsph wrote a final checkpoint"
            if status == "completed"
            else (
                "the run was stopped before its first checkpoint (checkpoints are written every "
                "checkpoints.wall_interval, 600 s by default, or checkpoints.interval of simulated time, "
                "on SIGINT/SIGTERM/SIGHUP and at the end)"
            )
        )
        raise SceneError(f"{out_dir}: no checkpoint to resume from: {how}; start the run again with --overwrite")


def _summary_status(path: Path) -> str | None:
    """The status recorded in a run's summary.json, None where there is none readable."""
    import json

    try:
        if path.is_file() and path.stat().st_size <= 1 << 20:
            status = json.loads(path.read_text()).get("status")
            return status if isinstance(status, str) else None
    except (OSError, ValueError, AttributeError):
        return None
    return None
