"""What scenes/collision_hires.yaml costs on this machine: the first blocks, timed, extrapolated.

    python benchmarks/bench_hires.py [--blocks 3] [--particles 50000] [--device cpu|cuda:0] [--unrelaxed]
                                     [--global-steps K] [--set KEY=VALUE ...]

Sets up the scene (the relaxed planets come from the cache; ``--unrelaxed`` skips the relaxation
and starts from the bare polytropes, which is what one can afford to time on a CPU when no
relaxed planet is cached yet), then advances ``--blocks`` blocks of the individual-step
integrator (each ends with every particle synchronised) and prints, per block, its simulated
length, substeps, force evaluations per particle and wall time; then the wall time per unit of
simulated time and the resulting estimate for the whole run to t_end (80 000 s). The estimate
assumes the rate of the first blocks: the impact shortens the shocked gas's steps, and the
merged body is denser than either planet, so the real run is slower than this, not faster.
The relaxation's own cost (a global-step run of 5-6 t_dyn per planet, done once) is separate:
with ``--relax-steps K`` the first K global steps of one planet's relaxation are timed too.
With ``--global-steps K`` the same collision is then set up again with ``integrator.timesteps:
global`` and K global steps after the first are timed and extrapolated the same way, so the two
estimates come from one process, one after the other.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warpsph  # noqa: E402
from warpsph.run import Simulation  # noqa: E402


def time_global_steps(sim, steps: int) -> tuple[float, float]:
    """Wall seconds of ``steps`` global steps of ``sim`` after a first, untimed one (it loads the
    kernels), and the simulated internal time they covered."""
    integ = sim.integrator
    integ.start()
    integ.step(integ.dt_next)
    wall, span = time.perf_counter(), 0.0
    for _ in range(steps):
        span += integ.dt_next
        integ.step(integ.dt_next)
    return time.perf_counter() - wall, span


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", type=int, default=3)
    ap.add_argument("--particles", type=int, default=50000, help="particles per planet")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--unrelaxed", action="store_true", help="start from the bare polytropes (no relaxation, no cache)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene override (repeatable)")
    ap.add_argument(
        "--global-steps",
        type=int,
        default=0,
        help="also time this many global steps of the same collision and extrapolate them to t_end",
    )
    ap.add_argument(
        "--relax-steps",
        type=int,
        default=0,
        help="also time this many global steps of one planet (its relaxation's cost)",
    )
    args = ap.parse_args()
    body = {"particles": args.particles}
    over = {"initial.bodies": [body, body], "scene.device": args.device, "output.snapshots": False}
    if args.unrelaxed:
        over.update(
            {
                "initial.relax.dynamical_times": 0.0,
                "initial.relax.max_dynamical_times": 0.0,
                "initial.relax.cache": False,
            }
        )
    from warpsph.config.scene import parse_override

    over.update(parse_override(item) for item in args.set)
    scene = warpsph.load_scene(ROOT / "scenes" / "collision_hires.yaml", over)
    wall = time.perf_counter()
    sim = Simulation(scene)
    print(
        f"set-up ({'bare polytropes' if args.unrelaxed else 'relaxed planets'}): {time.perf_counter() - wall:.1f} s",
        flush=True,
    )
    integ, t_unit = sim.integrator, sim.units.time
    integ.start()
    n = sim.state.count
    simulated = elapsed = 0.0
    evaluations = integ.particle_evaluations
    print("| block | simulated s | substeps | force evaluations / particle | wall s |")
    print("|---|---|---|---|---|")
    for b in range(args.blocks):
        substeps, before = integ.substeps, integ.particle_evaluations
        dt = integ.dt_next
        wall = time.perf_counter()
        integ.step(dt)
        w = time.perf_counter() - wall
        if b > 0:  # the first block loads (compiles) the generated kernels: not in the rate
            simulated += dt
            elapsed += w
        print(
            f"| {b} | {dt * t_unit:.1f} | {integ.substeps - substeps} "
            f"| {(integ.particle_evaluations - before) / n:.2f} | {w:.1f} |",
            flush=True,
        )
    if elapsed > 0.0:
        rate = elapsed / (simulated * t_unit)  # wall s per simulated s
        t_end = scene["time"]["t_end"]
        print(
            f"\nblocks 1..{args.blocks - 1}: {rate:.3g} wall s per simulated s; "
            f"to t_end = {t_end:g} s: {rate * t_end / 3600:.1f} h "
            f"({(integ.particle_evaluations - evaluations) / n:.1f} evaluations per particle so far)"
        )
    if args.global_steps:
        gsim = Simulation(
            warpsph.load_scene(ROOT / "scenes" / "collision_hires.yaml", {**over, "integrator.timesteps": "global"})
        )
        w, span = time_global_steps(gsim, args.global_steps)
        t_end = scene["time"]["t_end"]
        rate = w / (span * t_unit)
        print(
            f"global steps: {w / args.global_steps:.2f} s per step of {span * t_unit / args.global_steps:.1f} "
            f"simulated s: {rate:.3g} wall s per simulated s; to t_end = {t_end:g} s: {rate * t_end / 3600:.1f} h"
        )
    if args.relax_steps:
        planet = warpsph.load_scene(
            ROOT / "scenes" / "planet.yaml",
            {
                "initial.bodies": [{"particles": args.particles}],
                "scene.device": args.device,
                "initial.relax.dynamical_times": 0.0,
                "initial.relax.cache": False,
                "gravity.method": "tree",
            },
        )
        w, span = time_global_steps(Simulation(planet), args.relax_steps)
        t_dyn = 1.0  # internal time unit of a planet: sqrt(R^3 / (G M)), the relaxation's t_dyn
        print(
            f"relaxation, one planet, global steps: {w / args.relax_steps:.2f} s per "
            f"step, {span / args.relax_steps:.3g} t_dyn per step; 5 "
            f"t_dyn: {5 * t_dyn / (span / args.relax_steps) * w / args.relax_steps / 60:.0f} min"
        )


if __name__ == "__main__":
    main()
