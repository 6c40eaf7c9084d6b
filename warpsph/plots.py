"""Diagnostics figure of a run (PNG, matplotlib's Agg canvas; no pyplot state, no display).

Six panels over time: energies; energy error (E - E_0)/|E_grav,0|; change of linear and angular
momentum; centre of mass; r50 and r90 per body; central density per body. Input: the per-output
records of a run (``RunResult.diagnostics``) or a run's diagnostics.csv.

    python -m warpsph.plots OUT/diagnostics.csv [PNG]      (default PNG: next to the CSV)
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

from .io.atomic import atomic_path


def read_diagnostics_csv(path) -> list[dict]:
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items() if v not in ("", None)} for row in csv.DictReader(f)]


def _column(records, key):
    return np.array([r.get(key, np.nan) for r in records], dtype=np.float64)


def plot_diagnostics(records: list[dict], path, title: str = "") -> Path:
    """Write the diagnostics figure of ``records`` (dicts with 'time' and the diagnostics keys)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    path = Path(path)
    bodies = sorted({k.split("body")[-1] for r in records[:1] for k in r if k.startswith("r50_body")})
    # planet runs (SI, bodies) read in hours; other runs in their own time unit
    unit, per = ("h", 3600.0) if bodies else ("s", 1.0)
    t = _column(records, "time") / per
    fig = Figure(figsize=(13, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 3)

    ax = axes[0, 0]
    for key, label in (
        ("kinetic_energy", "kinetic"),
        ("thermal_energy", "thermal"),
        ("gravitational_energy", "gravitational"),
        ("total_energy", "total"),
    ):
        ax.plot(t, _column(records, key), label=label)
    ax.set_title("energies [J]")
    ax.legend(fontsize=8)

    ax = axes[0, 1]
    E = _column(records, "total_energy")
    Eg = _column(records, "gravitational_energy")
    scale = abs(Eg[0]) if len(Eg) and abs(Eg[0]) > 0 else max(abs(E[0]), 1e-300)
    ax.plot(t, (E - E[0]) / scale, color="k")
    ax.set_title("(E - E0) / |E_grav,0|" if abs(Eg[0]) > 0 else "(E - E0) / |E0|")
    ax.axhline(0.0, color="0.7", lw=0.5)

    ax = axes[0, 2]
    # changes relative to a scale of the run: P by sqrt(2 M E_kin,max), L by that times r90 of body 0
    kinetic = np.nanmax(_column(records, "kinetic_energy"))
    mass = records[0].get("total_mass")
    p_scale = math.sqrt(2.0 * mass * kinetic) if mass and kinetic > 0 else 1.0
    r90 = records[0].get("r90_body0", 1.0)
    plotted = False
    for prefix, label, scale in (("momentum", "P", p_scale), ("angular_momentum", "L", p_scale * r90)):
        comps = np.stack([_column(records, f"{prefix}_{c}") for c in "xyz"], axis=1)
        delta = np.linalg.norm(comps - comps[0], axis=1) / scale
        keep = delta > 0
        if keep.any():
            ax.semilogy(t[keep], delta[keep], marker=".", ms=3, label=f"|{label} - {label}0|")
            plotted = True
    ax.set_title("momentum change (relative)" if mass else "momentum change [SI]")
    if plotted:
        ax.legend(fontsize=8)

    ax = axes[1, 0]
    for c in "xyz":
        ax.plot(t, _column(records, f"com_{c}"), label=c)
    ax.set_title("centre of mass [m]")
    ax.legend(fontsize=8)

    ax = axes[1, 1]
    for b in bodies:
        line = ax.plot(t, _column(records, f"r50_body{b}"), label=f"r50 body {b}")[0]
        ax.plot(t, _column(records, f"r90_body{b}"), ls="--", color=line.get_color(), label=f"r90 body {b}")
    centres = [f"centre_{a}_body{b}" for b in ("0", "1") for a in "xyz"]
    if len(bodies) >= 2 and all(k in records[0] for k in centres):
        c0 = np.stack([_column(records, f"centre_{a}_body0") for a in "xyz"], axis=1)
        c1 = np.stack([_column(records, f"centre_{a}_body1") for a in "xyz"], axis=1)
        ax.plot(t, np.linalg.norm(c1 - c0, axis=1), color="k", lw=1.2, label="separation 0-1")
    ax.set_title("body radii (r50, r90), separation [m]")
    if bodies:
        ax.legend(fontsize=7, loc="upper right", framealpha=0.7)

    ax = axes[1, 2]
    for b in bodies:
        ax.plot(t, _column(records, f"central_density_body{b}"), label=f"body {b}")
    ax.set_title("central density [kg/m^3]")
    if bodies:
        ax.legend(fontsize=8)

    for ax in axes.flat:
        ax.set_xlabel(f"time [{unit}]")
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6))
        ax.title.set_fontsize(10)
    if title:
        fig.suptitle(f"{title}: diagnostics", fontsize=12, fontweight="bold")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    return path


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print("usage: python -m warpsph.plots DIAGNOSTICS.csv [OUT.png]", file=sys.stderr)
        return 2
    src = Path(argv[0])
    dst = Path(argv[1]) if len(argv) > 1 else src.with_suffix(".png")
    try:
        records = read_diagnostics_csv(src)
    except OSError as exc:
        print(f"warpsph: error: {src}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    if not records:
        print(f"warpsph: error: {src}: no rows", file=sys.stderr)
        return 2
    print(plot_diagnostics(records, dst, title=src.parent.name))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
