"""Running a scene: set-up, the time loop, outputs, the final comparison and the summary.

The library entry point is :func:`run`; the command line (cli.py) calls it too.
"""

from __future__ import annotations

import math
import sys
import time as clock
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import warp as wp

from . import diagnostics
from .errors import Interrupted, NumericalError, OutputError, SceneError
from .io.checkpoint import Checkpoint, latest_valid
from .initial import build_initial
from .integrators import make_integrator
from .physics import ForceModel
from .scene import Scene
from .state import ParticleState


class UnstableTimeStepWarning(UserWarning):
    """A fixed time step above the Courant limit (but below the refusal threshold)."""


@dataclass
class RunResult:
    """What a run leaves: the summary dict, the final particles (scene units), the output folder."""

    summary: dict
    final: dict
    out_dir: Path | None = None
    diagnostics: list = field(default_factory=list)


def _no_step_cause(state, units) -> str:
    """Why no step is possible from a finite state: the particle whose internal energy reaches 0
    soonest at its current de/dt (rk45 then rejects every step: the stages' e < 0 gives a
    non-finite sound speed). Empty if no energy is falling."""
    e, dedt = state.Y.numpy()[:, 6].astype(np.float64), state.F.numpy()[:, 6].astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_zero = np.where((dedt < 0) & np.isfinite(e), e / -dedt, np.inf)
    i = int(np.argmin(t_zero))
    if not np.isfinite(t_zero[i]):
        return ""
    return (
        f"; internal_energy of particle_id {int(state.particle_id[i])} is {e[i] * units.specific_energy:.3e} "
        f"and reaches 0 within {t_zero[i] * units.time:.3e} (de/dt = {dedt[i] * units.specific_energy / units.time:.3e})"
    )


def _describe_bad_state(state) -> str:
    """Name the first non-finite (or negative-energy) quantity and how many particles hold it."""
    Y = state.Y.numpy()
    rho = state.density.numpy()
    p = state.pressure.numpy()
    checks = [
        ("position", ~np.all(np.isfinite(Y[:, 0:3]), axis=1)),
        ("velocity", ~np.all(np.isfinite(Y[:, 3:6]), axis=1)),
        ("internal_energy", ~np.isfinite(Y[:, 6])),
        ("density", ~np.isfinite(rho)),
        ("pressure", ~np.isfinite(p)),
    ]
    for name, bad in checks:
        if bad.any():
            first = int(state.particle_id[np.argmax(bad)])
            return f"{name} is non-finite for {int(bad.sum())} particle(s) (first: particle_id {first})"
    neg = Y[:, 6] < 0
    if neg.any():
        first = int(state.particle_id[np.argmax(neg)])
        return f"internal_energy is negative for {int(neg.sum())} particle(s) (first: particle_id {first}, e = {Y[np.argmax(neg), 6]:.3e})"
    return "a non-finite value appeared"


class Simulation:
    """One scene on one device: state, force model, integrator, outputs."""

    def __init__(self, scene: Scene, device: str | None = None):
        self.scene = scene
        self.device = device or scene["scene"]["device"]
        try:
            wp.get_device(self.device)
        except (ValueError, RuntimeError, KeyError):
            raise SceneError(f"scene.device: device '{self.device}' is not available (have: {', '.join(d.alias for d in wp.get_devices())})") from None
        if scene["initial"]["kind"] == "planets":
            # relaxation hook: the planets are relaxed (or read from the cache) on this run's device
            from .initial.planets import planets_setup

            self.setup = planets_setup(scene, device=self.device)
        else:
            self.setup = build_initial(scene)
        self.units = self.setup.units
        self.dimension = scene.dimension
        self.state = ParticleState(self.setup.particles, self.dimension, scene["scene"]["precision"], self.device)
        self.model = ForceModel(scene, self.state, internal=self.setup.internal)
        self.integrator = make_integrator(self.model, scene)
        self.integrator.t_scale = self.t_end = scene["time"]["t_end"] / self.units.time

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
        grav = None
        if self.model.gravity is not None:
            grav = self.model.gravity.energy() * self.units.energy
        out = diagnostics.conserved(particles, grav)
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
    from .preflight import check_scene, check_steps

    check_scene(scene.data, out_dir)  # memory, disk, outputs and steps, before any set-up
    if out_dir is not None and resume_from is None:
        from .io.outputs import check_output_dir

        check_output_dir(Path(out_dir), overwrite)  # refuse before any set-up work (relaxation)
    sim = Simulation(scene, device)
    integ, units = sim.integrator, sim.units
    cfg = scene["integrator"]
    fixed_dt = None if cfg["dt"] == "adaptive" else cfg["dt"] / units.time
    if resume_from is None:
        scalars = integ.start()
        if fixed_dt is not None:
            _check_fixed_dt(cfg, integ, fixed_dt, scalars["dt"], units)
        else:
            check_steps("the Courant and force limits at t = 0", sim.t_end, scalars["dt"], cfg["max_steps"])
    else:
        if not resume_from.time < sim.t_end:
            raise SceneError(f"time.t_end: {scene['time']['t_end']:g} is not after the checkpoint's time {resume_from.time * units.time:g} ({resume_from.path})")
        restore_checkpoint(sim, resume_from)
    wp.synchronize_device(sim.device)
    t_startup = clock.perf_counter() - t_wall0

    writer = None
    if out_dir is not None:
        from .io.outputs import OutputWriter

        try:
            writer = OutputWriter(out_dir, scene, units, sim.dimension, overwrite=overwrite, resume=resume_from)
        except OSError as exc:
            raise OutputError(f"cannot write {exc.filename or out_dir}: {exc.strerror or exc}; no checkpoint") from None
        if writer.lock is not None:
            held.append(writer.lock)

    t_end = sim.t_end
    interval = scene["time"]["output_interval"] / units.time
    n_outputs = int(math.floor(t_end / interval + 1e-9))
    output_times = [k * interval for k in range(1, n_outputs + 1)]
    if not output_times or output_times[-1] < t_end * (1 - 1e-12):
        output_times.append(t_end)
    ck_cfg = scene["checkpoints"]
    ck_interval = None if ck_cfg["interval"] is None else ck_cfg["interval"] / units.time
    records = [] if resume_from is None else list(resume_from.records)
    timers = {"output": 0.0, "first_step": 0.0, "stepping_before": 0.0 if resume_from is None else resume_from.elapsed_stepping_s}

    def output(t, step):
        t1 = clock.perf_counter()
        particles = sim.host_particles()
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported just below
            diag = sim.diagnostics_now(particles)
        bad = [name for name, value in diag.items() if isinstance(value, float) and not math.isfinite(value)]
        if bad:  # e.g. a kinetic energy beyond the float range: the run cannot be trusted
            raise NumericalError(f"step {step}, t = {t * units.time:.6g}: {bad[0]} is {diag[bad[0]]!r} (diagnostics non-finite: {', '.join(bad)})")
        records.append({"time": t * units.time, **diag})
        if writer is not None:
            _guard_io(writer, lambda: writer.write(particles, t * units.time, diag))
        timers["output"] += clock.perf_counter() - t1

    if resume_from is None:
        t, step, k_out = 0.0, 0, 0
    else:
        t, step, k_out = resume_from.time, resume_from.step, resume_from.next_output

    bar = None
    if progress:
        from .progress import progress_bar

        bar = progress_bar(float(scene["time"]["t_end"]), t * units.time, sys.stderr)

    def checkpoint(note=None):
        if writer is None:
            return None
        elapsed = timers["stepping_before"] + (clock.perf_counter() - t_step0) - (timers["output"] - timers["output_before_loop"]) - timers["first_step"]
        ckpt = make_checkpoint(sim, scene, t, step, k_out, writer.index, records, elapsed)
        return _guard_io(writer, lambda: writer.write_checkpoint(ckpt, ck_cfg["keep"]))

    steps_this_session = 0
    last_ck_wall = clock.perf_counter()
    next_ck = None if ck_interval is None else (math.floor(t / ck_interval + 1e-9) + 1) * ck_interval
    try:
        if resume_from is None:
            output(0.0, 0)
        timers["output_before_loop"] = timers["output"]
        t_step0 = clock.perf_counter()
        while k_out < len(output_times):
            target = output_times[k_out]
            dt = fixed_dt if fixed_dt is not None else integ.dt_next
            if not (dt > 0.0 and math.isfinite(dt)):
                raise NumericalError(f"step {step}, t = {t * units.time:.6g}: the time step is {dt!r} (dt limit non-finite)")
            remaining = target - t
            if dt >= remaining * (1.0 - 1e-9):
                dt = remaining
            try:
                dt_taken, scalars = integ.step(dt)
            except NumericalError as exc:  # raised inside a step (rk45: no step size is accepted)
                raise NumericalError(f"step {step + 1}, t = {t * units.time:.6g}: {exc}{_no_step_cause(sim.state, units)}") from None
            step += 1
            steps_this_session += 1
            if steps_this_session == 1:
                # The first step loads (or compiles) the integrator's kernels and captures the
                # step graph: it counts as start-up, not as stepping.
                wp.synchronize_device(sim.device)
                timers["first_step"] = clock.perf_counter() - t_step0
            t = target if dt_taken == remaining else t + dt_taken
            if scalars["bad"] != 0.0:
                raise NumericalError(f"step {step}, t = {t * units.time:.6g}: {_describe_bad_state(sim.state)}")
            if step >= cfg["max_steps"]:
                raise NumericalError(f"step {step}, t = {t * units.time:.6g}: reached integrator.max_steps ({cfg['max_steps']})")
            if bar is not None:
                bar.set_postfix_str(f"step {step} dt {dt_taken * units.time:.3g}", refresh=False)
                bar.update(min(t * units.time, bar.total) - bar.n)  # redraws at most every 0.1 s
            if t >= target:
                k_out += 1
                output(t, step)
                sim.model.refit_grid()
            due = next_ck is not None and t >= next_ck * (1 - 1e-12)
            if ck_cfg["wall_interval"] is not None and clock.perf_counter() - last_ck_wall >= ck_cfg["wall_interval"]:
                due = True
            if due and k_out < len(output_times):
                checkpoint()
                last_ck_wall = clock.perf_counter()
                if next_ck is not None:
                    next_ck = (math.floor(t / ck_interval + 1e-9) + 1) * ck_interval
            reason = should_stop() if should_stop is not None else None
            if reason and k_out < len(output_times):
                path = checkpoint()
                if bar is not None:
                    bar.close()
                message = f"interrupted by {reason} at step {step}, t = {t * units.time:.6g}"
                if path is not None:
                    message += f"; checkpoint {path}; continue with --resume {writer.out_dir}"
                    _guard_io(writer, lambda: writer.write_summary({"status": "interrupted", "reason": reason, "note": message, "steps": step, "t": t * units.time, "checkpoint": str(path)}))
                raise Interrupted(message, reason)
    except NumericalError as exc:
        if bar is not None:
            bar.close()
        kept = f"; last good snapshot: {writer.last_snapshot}" if writer is not None and writer.last_snapshot else ""
        message = f"numerical failure at {exc}{kept}"
        if writer is not None:
            _guard_io(writer, lambda: writer.write_summary({"status": "failed", "error": message, "steps": step, "t": t * units.time}))
        raise NumericalError(message) from None
    wp.synchronize_device(sim.device)
    loop_output = timers["output"] - timers["output_before_loop"]
    t_stepping = timers["stepping_before"] + clock.perf_counter() - t_step0 - loop_output - timers["first_step"]
    t_startup += timers["first_step"]
    if bar is not None:
        bar.close()

    final = sim.host_particles()
    n = sim.state.count
    timed_steps = step - (1 if resume_from is None else 2)
    summary = {
        "status": "completed",
        "scene": scene["scene"]["name"],
        "device": sim.device,
        "precision": scene["scene"]["precision"],
        "integrator": integ.name,
        "particles": n,
        "steps": step,
        "rhs_evaluations": integ.evaluations,
        "t_end": t * units.time,
        "wall_time_s": {
            "startup": t_startup,
            "stepping": t_stepping,
            "output": timers["output"],
            "total": clock.perf_counter() - t_wall0,
        },
        "particle_updates_per_s": n * timed_steps / t_stepping if t_stepping > 0 and timed_steps > 0 else None,
        "cost_per_particle_step_s": t_stepping / (n * timed_steps) if timed_steps > 0 else None,
    }
    if resume_from is not None:
        summary["resumed_from"] = str(resume_from.path)
    if hasattr(integ, "rejected_steps"):
        summary["rejected_steps"] = integ.rejected_steps
    if scene["verification"] is not None:
        from .verification import riemann_errors

        summary["l1_errors"] = riemann_errors(scene, final, t * units.time)
    if records:
        first, last = records[0], records[-1]
        scale = max(abs(first["total_energy"]), 1e-300)
        summary["relative_energy_change"] = (last["total_energy"] - first["total_energy"]) / scale
        if abs(first.get("gravitational_energy", 0.0)) > 0:
            # the measure of the README and diagnostics.png: largest |E - E_0| / |E_grav,0|
            summary["energy_error_over_grav"] = max(abs(r["total_energy"] - first["total_energy"]) for r in records) / abs(first["gravitational_energy"])
    if writer is not None:
        _guard_io(writer, lambda: writer.write_summary(summary))
        if sim.model.gravity is not None and records:
            from .plots import plot_diagnostics

            _guard_io(writer, lambda: plot_diagnostics(records, writer.out_dir / "diagnostics.png", title=scene["scene"]["name"]))
    return RunResult(summary=summary, final=final, out_dir=None if writer is None else writer.out_dir, diagnostics=records)


def _check_fixed_dt(cfg, integ, fixed_dt, limit, units) -> None:
    """Refuse a fixed dt beyond what the integrator survives; warn above the Courant limit."""
    if fixed_dt > integ.stability_multiple * limit and not cfg["allow_unstable_dt"]:
        raise SceneError(
            f"integrator.dt: {cfg['dt']:g} is {fixed_dt / limit:.1f}x the Courant limit {limit * units.time:.3g} "
            f"at t = 0, beyond what {integ.name} survives ({integ.stability_multiple:g}x); "
            "use a smaller dt, dt: adaptive, or integrator.allow_unstable_dt: true"
        )
    if fixed_dt > limit:
        warnings.warn(
            f"integrator.dt = {cfg['dt']:g} exceeds the Courant limit {limit * units.time:.3g} at t = 0 "
            f"({fixed_dt / limit:.1f}x)",
            UnstableTimeStepWarning,
            stacklevel=4,  # the caller of run()
        )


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


# --------------------------------------------------------------------------- checkpoints


def make_checkpoint(sim, scene, t, step, next_output, output_index, records, elapsed) -> Checkpoint:
    integ, st = sim.integrator, sim.state
    return Checkpoint(
        scene_yaml=scene.to_yaml(),
        time=t,
        step=step,
        dt_next=float(integ.dt_next),
        next_output=next_output,
        output_index=output_index,
        integrator=integ.name,
        evaluations=integ.evaluations,
        rejected_steps=getattr(integ, "rejected_steps", 0),
        grid_dims=tuple(sim.model.grid.dims),
        grid_cell=float(sim.model.grid.cell_size),
        elapsed_stepping_s=elapsed,
        records=records,
        Y=st.Y.numpy(),
        F=st.F.numpy(),
        smoothing_length=st.smoothing_length.numpy(),
        masses=st.mass.numpy(),
        particle_id=st.particle_id,
        body=st.body,
        extra={name: values.numpy() for name, values in sim.model.extra_state().items()},
    )


def restore_checkpoint(sim, ckpt: Checkpoint) -> None:
    """Put a checkpoint's state into a freshly built Simulation of the same scene."""
    st, integ = sim.state, sim.integrator
    if ckpt.Y.shape != tuple(st.Y.shape) or ckpt.integrator != integ.name:
        raise SceneError(f"{ckpt.path}: does not match the scene (particles {ckpt.Y.shape[0]} vs {st.count}, integrator {ckpt.integrator} vs {integ.name})")
    st.Y.assign(ckpt.Y.astype(st.numpy_type))
    st.F.assign(ckpt.F.astype(st.numpy_type))
    st.smoothing_length.assign(ckpt.smoothing_length.astype(st.numpy_type))
    st.mass.assign(ckpt.masses.astype(st.numpy_type))
    for name, values in sim.model.extra_state().items():
        if name not in (ckpt.extra or {}):
            raise SceneError(f"{ckpt.path}: does not match the scene (no {name} in the checkpoint)")
        values.assign(ckpt.extra[name].astype(st.numpy_type))
    sim.model.grid.restore(ckpt.grid_dims, ckpt.grid_cell)
    sim.model.grid_arrays()
    sim.model.reducer.max(st.smoothing_length, "h_max")
    integ.dt_next = ckpt.dt_next
    integ.evaluations = ckpt.evaluations
    if hasattr(integ, "rejected_steps"):
        integ.rejected_steps = ckpt.rejected_steps


def resume(out_dir, device: str | None = None, progress: bool = False, should_stop=None, overrides: dict | None = None) -> RunResult:
    """Continue the run in ``out_dir`` from its newest valid checkpoint.

    The folder is locked first (a second resume of it is refused). ``overrides`` may change only
    the keys of :data:`warpsph.resume_rules.RESUME_KEYS` (e.g. a later ``time.t_end``)."""
    from .io.lock import FolderLock
    from .resume_rules import resumable_scene

    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise SceneError(f"{out_dir}: no such run folder to resume")
    lock = FolderLock(out_dir)
    try:
        ckpt = latest_valid(out_dir / "checkpoints")
        scene = resumable_scene(out_dir, ckpt, overrides or {})
        return run(scene, out_dir=out_dir, device=device, progress=progress, should_stop=should_stop, resume_from=ckpt)
    finally:
        lock.release()
