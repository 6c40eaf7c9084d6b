"""The performance table: every figure beside its previous value from benchmarks/results.json.

    python benchmarks/run.py            # measure, print the table with ratios to the stored run
    python benchmarks/run.py --save     # ... and store this run as the new reference
    python benchmarks/run.py --quick    # smaller sizes (no 10^6 rows)

Rows:
  tube N        particle updates/s of leapfrog steps of the lab tube (1-D, ~21 neighbours)
  hydro3d N     particle updates/s of leapfrog steps of a uniform 3-D gas (~50 neighbours)
  gravity N     pair interactions/s of the direct-sum gravity kernel
  ... 1 thread  the same figure with the pair loops on one host thread, measured beside it
  ... speed-up  the all-threads figure over the 1-thread one (two cores: target >= 1.7)
  scene NAME    wall time of a reference scene run (seconds, lower is better)
Figures without "1 thread" use every core (WARPSPH_THREADS, default all; parallel.py splits
pair loops from parallel.SPLIT_ABOVE particles on). Each size is warmed up first (kernel
compilation and graph capture are not timed). Ratios are this run's figure over the stored
one (>1 is faster for rates, slower for times).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import warp as wp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warpsph  # noqa: E402
from warpsph.config.params import Params  # noqa: E402
from warpsph.integrate.integrators import Leapfrog  # noqa: E402
from warpsph.model.force_model import ForceModel  # noqa: E402
from warpsph.model.state import InitialParticles, ParticleState  # noqa: E402

RESULTS = Path(__file__).with_name("results.json")
SOD = ROOT / "scenes" / "sod.yaml"


def _time_steps(integ, steps: int) -> float:
    integ.start()
    integ.step(integ.dt_next)  # loads kernels, runs the step directly
    integ.step(integ.dt_next)  # captures the step graph
    wp.synchronize()
    t0 = time.perf_counter()
    for _ in range(steps):
        integ.step(integ.dt_next)
    wp.synchronize()
    return time.perf_counter() - t0


def _threads(threads: int | None) -> None:
    """Thread count for the models built next (parallel.Launcher reads WARPSPH_THREADS)."""
    if threads is None:
        os.environ.pop("WARPSPH_THREADS", None)
    else:
        os.environ["WARPSPH_THREADS"] = str(threads)


def tube_rate(n: int, steps: int, threads: int | None = None) -> float:
    _threads(threads)
    scene = warpsph.load_scene(
        SOD, {"initial.particles": n, "hydro.smoothing.length": 0.01 * 400 / n, "integrator.method": "leapfrog"}
    )
    sim = warpsph.Simulation(scene)
    return n * steps / _time_steps(sim.integrator, steps)


def hydro3d_rate(n: int, steps: int, neighbours: float = 50.0, threads: int | None = None) -> float:
    """Uniform gas on a jittered cubic lattice in a unit-density box; h from the neighbour count
    N = (4/3) pi (2h)^3 n_density."""
    _threads(threads)
    side = int(round(n ** (1 / 3)))
    n = side**3
    rng = np.random.default_rng(0)
    g = (np.arange(side) + 0.5) / side
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    x += rng.uniform(-0.1, 0.1, x.shape) / side
    h = (neighbours * 3 / (32 * math.pi * n)) ** (1 / 3)
    init = InitialParticles(
        positions=x,
        velocities=rng.normal(0, 0.01, x.shape),
        masses=np.full(n, 1.0 / n),
        internal_energy=np.full(n, 1.0),
        smoothing_length=np.full(n, h),
        particle_id=np.arange(n),
    )
    scene = warpsph.load_scene(SOD, {"integrator.method": "leapfrog", "hydro.viscosity.sound_speed": "adiabatic"})
    state = ParticleState(init, 3, "float64", "cpu")
    integ = Leapfrog(ForceModel(Params.from_scene(scene), state), Params.from_scene(scene).integrator)
    return n * steps / _time_steps(integ, steps)


def gravity_rate(n: int, repeats: int, threads: int | None = None) -> float:
    from warpsph.kernels import gravity as gk
    from warpsph.model.parallel import Launcher, available_threads

    _threads(threads)
    rng = np.random.default_rng(1)
    x = wp.array(rng.normal(0, 1, (n, 3)), dtype=wp.vec3d)
    m = wp.array(np.full(n, 1.0 / n), dtype=wp.float64)
    h = wp.array(np.full(n, 0.05), dtype=wp.float64)
    ones = wp.array(np.ones(n), dtype=wp.float64)
    F = wp.zeros((n, 7), dtype=wp.float64)
    pot = wp.zeros(n, dtype=wp.float64)
    args = [x, m, h, ones, ones, wp.float64(1.0), wp.float64(0.0), n, ones]  # G, softening (unused: adaptive)
    kernel = gk.direct_gravity_kernel(False, wp.float64)
    launcher = Launcher("cpu", n, threads=available_threads())

    def launch():
        launcher.split(
            "gravity",
            lambda part, parts, dim: wp.launch(kernel, dim=dim, inputs=[part, parts, n, *args], outputs=[F, pot]),
        )

    launch()
    wp.synchronize()
    t0 = time.perf_counter()
    for _ in range(repeats):
        launch()
    wp.synchronize()
    return n * (n - 1) * repeats / (time.perf_counter() - t0)


def scene_time(path: Path, overrides: dict) -> float:
    scene = warpsph.load_scene(path, overrides)
    warpsph.run(scene)  # warm-up
    return warpsph.run(scene).summary["wall_time_s"]["total"]


def measure(quick: bool) -> dict:
    big = [] if quick else [1_000_000]
    rows = {}
    for n in [1000, 10_000, 100_000, *big]:
        rows[f"tube {n:.0e} particle-updates/s"] = tube_rate(n, 20 if n < 10**6 else 5)
    one = tube_rate(100_000, 20, threads=1)
    rows["tube 1e+05 particle-updates/s, 1 thread"] = one
    rows["tube 1e+05 speed-up"] = rows["tube 1e+05 particle-updates/s"] / one
    for n in [1000, 10_000, 100_000, *big]:
        rows[f"hydro3d {n:.0e} particle-updates/s"] = hydro3d_rate(n, 10 if n < 10**6 else 2)
    one = hydro3d_rate(100_000, 10, threads=1)
    rows["hydro3d 1e+05 particle-updates/s, 1 thread"] = one
    rows["hydro3d 1e+05 speed-up"] = rows["hydro3d 1e+05 particle-updates/s"] / one
    for n in [1000, 4000]:
        rows[f"gravity {n:.0e} pairs/s"] = gravity_rate(n, 10)
    one = gravity_rate(4000, 10, threads=1)
    rows["gravity 4e+03 pairs/s, 1 thread"] = one
    rows["gravity 4e+03 speed-up"] = rows["gravity 4e+03 pairs/s"] / one
    _threads(None)
    rows["scene sod.yaml wall s"] = scene_time(SOD, {})
    rows["scene sod_classic.yaml wall s"] = scene_time(ROOT / "scenes" / "sod_classic.yaml", {})
    rows["scene planet.yaml (150 particles, 2 t_dyn) wall s"] = scene_time(
        ROOT / "scenes" / "planet.yaml",
        {"initial.bodies": [{"particles": 150}], "time.t_end": 3500.0, "time.output_interval": 3500.0},
    )
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--save", action="store_true", help="store this run as the reference")
    ap.add_argument("--quick", action="store_true", help="skip the 10^6-particle rows")
    args = ap.parse_args()
    previous = json.loads(RESULTS.read_text()) if RESULTS.exists() else {"rows": {}}
    rows = measure(args.quick)
    print(f"| figure | this run | previous ({previous.get('date', 'none')}) | ratio |")
    print("|---|---|---|---|")
    for name, value in rows.items():
        old = previous["rows"].get(name)
        ratio = "" if old is None else f"{value / old:.2f}"
        print(f"| {name} | {value:.4g} | {'' if old is None else f'{old:.4g}'} | {ratio} |")
    if args.save:
        RESULTS.write_text(
            json.dumps(
                {
                    "date": time.strftime("%Y-%m-%d"),
                    "machine": platform.processor() or platform.machine(),
                    "rows": rows,
                },
                indent=2,
            )
            + "\n"
        )
        print(f"saved {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
