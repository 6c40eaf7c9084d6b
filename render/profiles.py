"""The 1-D figure: density, pressure, internal energy and velocity against x at the last snapshot,
SPH particles as markers and, for a Riemann problem (a shock tube), the exact solution as a line.

matplotlib with the Agg backend; no pyvista.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from render.errors import RenderError, writing
from render.output import RunOutput
from render.units import TimeFormatter, Units

PANELS = (  # (snapshot dataset, exact-solution key, quantity for the unit label)
    ("Densities", "density", "density"),
    ("Pressures", "pressure", "pressure"),
    ("InternalEnergies", "internal_energy", "internal_energy"),
    ("Velocities", "velocity", "velocity"),
)


def _state(section: dict, side: str):
    from warpsph.verify.exact.riemann import GasState

    s = section.get(side)
    if not isinstance(s, dict):
        raise KeyError(side)
    return GasState(density=float(s["density"]), velocity=float(s.get("velocity", 0.0)), pressure=float(s["pressure"]))


def exact_solution(scene: dict):
    """A RiemannSolution for a ``riemann_tube`` scene, or None when the scene is not one.

    Returns None (with a warning) when the scene is a tube but the exact solver is unavailable.
    """
    initial = scene.get("initial") if isinstance(scene, dict) else None
    if not isinstance(initial, dict) or initial.get("kind") != "riemann_tube":
        return None
    try:
        from warpsph.verify.exact.riemann import RiemannSolution

        gamma = float((scene.get("gas") or {})["gamma"])
        return RiemannSolution(
            _state(initial, "left"), _state(initial, "right"), gamma, x0=float(initial.get("interface", 0.0))
        )
    except ImportError as exc:
        warnings.warn(f"exact Riemann solver unavailable ({exc}); plotting SPH profiles only", stacklevel=2)
    except (KeyError, TypeError, ValueError) as exc:
        warnings.warn(f"scene.yaml: incomplete riemann_tube ({exc}); plotting SPH profiles only", stacklevel=2)
    return None


def _profile_data(run: RunOutput, snapshot: int) -> dict:
    """x, density, pressure, internal_energy, velocity and time from a snapshot (else last frame)."""
    if run.snapshots:
        snap = run.read_snapshot(snapshot)
        try:
            coords = np.asarray(snap["Coordinates"], dtype=np.float64).reshape(len(snap["Coordinates"]), -1)
            vel = np.asarray(snap["Velocities"], dtype=np.float64).reshape(len(snap["Velocities"]), -1)
            out = {k: np.asarray(snap[ds], dtype=np.float64).ravel() for ds, k, _ in PANELS[:3]}
        except KeyError as exc:
            raise RenderError(f"{snap['path']}: PartType0 has no {exc} dataset") from None
        out.update(x=coords[:, 0], velocity=vel[:, 0], time=float(snap.get("Time", 0.0)))
        return out
    frames = run.require_frames()
    frame = run.read_frame(snapshot if -len(frames) <= snapshot < len(frames) else -1)
    try:
        vel = frame.arrays["velocity"].reshape(len(frame), -1)
        out = {k: np.asarray(frame.arrays[k], dtype=np.float64).ravel() for _, k, _ in PANELS[:3]}
    except KeyError as exc:
        raise RenderError(f"frame at t={frame.time}: no {exc} array") from None
    out.update(x=frame.points[:, 0], velocity=vel[:, 0], time=frame.time)
    return out


def profiles_figure(out_dir, path=None, *, snapshot: int = -1, dpi: int = 150, overwrite: bool = True):
    """Write the four-panel profile figure (PNG) and return ``(path, matplotlib Figure)``.

    ``path`` defaults to ``OUT_DIR/profiles.png``; ``snapshot`` indexes the snapshots (-1: last).
    """
    from matplotlib.figure import Figure  # a bare Figure renders with Agg; no pyplot, no display

    run = out_dir if isinstance(out_dir, RunOutput) else RunOutput(out_dir)
    path = Path(path) if path is not None else run.dir / "profiles.png"
    from render.targets import check_targets

    check_targets(run.dir, [path], overwrite)
    data = _profile_data(run, snapshot)
    units: Units = run.units
    exact = exact_solution(run.scene)
    t = data["time"]
    order = np.argsort(data["x"], kind="stable")
    x = data["x"][order]

    fig = Figure(figsize=(10, 7.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    xs = np.linspace(x.min(), x.max(), 2000) if x.size else np.zeros(0)
    sol = None
    if exact is not None and x.size and t > 0:
        try:
            sol = exact.sample(xs, t)
        except ValueError as exc:
            warnings.warn(f"exact solution not sampled ({exc}); plotting SPH profiles only", stacklevel=2)
    window = scoring_window(run.scene)
    l1 = l1_errors(run)
    for ax, (_, key, quantity) in zip(axes, PANELS, strict=True):
        if window is not None:
            ax.axvspan(*window, color="0.92", zorder=0, label="L1 window")
        if key in l1:
            ax.text(
                0.98,
                0.96,
                f"L1 = {l1[key]:.4g}",
                transform=ax.transAxes,
                ha="right",
                va="top",
                fontsize=9,
                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.7", alpha=0.9),
            )
        ax.plot(x, data[key][order], ".", ms=3, color="tab:blue", label="SPH")
        if sol is not None:
            ax.plot(xs, np.asarray(sol[key], dtype=np.float64), "-", lw=1.2, color="black", label="exact", zorder=3)
        ax.set_ylabel(units.label(quantity))
        ax.grid(alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel(units.label("x"))
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=3, frameon=False)
    title = TimeFormatter(units.time, t)(t)
    if sol is not None:
        title += f"   (exact Riemann solution, gamma = {exact_gamma(exact):g})"
    fig.suptitle(title)

    from warpsph.io.atomic import atomic_path

    with writing(path), atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return path, fig


def scoring_window(scene: dict) -> tuple[float, float] | None:
    """The x window of the L1 errors (scene section verification), or None."""
    v = scene.get("verification") if isinstance(scene, dict) else None
    try:
        lo, hi = (float(w) for w in v["window"])
    except (TypeError, KeyError, ValueError):
        return None
    return (lo, hi) if lo < hi else None


def l1_errors(run: RunOutput) -> dict:
    """The run's L1 errors against the exact solution (summary.json), by quantity; {} if none."""
    import json

    path = run.dir / "summary.json"
    try:
        errors = json.loads(path.read_text()).get("l1_errors") or {}
    except (OSError, ValueError, AttributeError):
        return {}
    return {k: float(v) for k, v in errors.items() if isinstance(v, (int, float))}


def exact_gamma(exact) -> float:
    return float(getattr(exact, "gamma", float("nan")))
