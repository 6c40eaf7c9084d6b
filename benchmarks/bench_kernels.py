"""Where a block of the collision goes, kernel by kernel (one thread, no captured graphs).

    python benchmarks/bench_kernels.py [--particles 3000] [--blocks 2] [--timesteps individual|global]
                                       [--gravity direct|tree] [--scene scenes/collision.yaml] [--unrelaxed]
                                       [--set KEY=VALUE ...] [--no-density-list]

Runs ``--scene`` (scenes/collision.yaml; scenes/collision_hires.yaml takes its relaxed planets
from the same cache as a run of that scene; another scene, e.g. scenes/evrard.yaml, gets
``--particles`` as initial.particles) with ``--particles`` per body (relaxed once, cached;
``--unrelaxed``: the bare bodies) for ``--blocks``
steps of the time loop (blocks with individual steps) with WARPSPH_THREADS=1 and
WARPSPH_NO_GRAPHS=1, every warp.launch timed by kernel name, and prints the kernels by total
time: the cost split of a step, independent of how busy the second core is. Run it for two
checkouts (PYTHONPATH=...) to compare a change kernel by kernel.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time
from pathlib import Path

os.environ["WARPSPH_NO_GRAPHS"] = "1"  # launches one by one, so each can be timed
os.environ["WARPSPH_THREADS"] = "1"
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warp as wp  # noqa: E402

import warpsph  # noqa: E402
from warpsph.run import Simulation  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=3000, help="particles per body")
    ap.add_argument("--blocks", type=int, default=2)
    ap.add_argument("--timesteps", default="individual", choices=("individual", "global"))
    ap.add_argument("--gravity", default=None, choices=("direct", "tree"), help="default: the scene's")
    ap.add_argument(
        "--scene", default=str(ROOT / "scenes" / "collision.yaml"), help="a two-body planets scene, or another"
    )
    ap.add_argument("--unrelaxed", action="store_true", help="start from the bare bodies (no relaxation, no cache)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene override (repeatable)")
    ap.add_argument(
        "--no-density-list", action="store_true", help="the density pass without its candidate list (ForceModel)"
    )
    args = ap.parse_args()
    if args.no_density_list:
        from warpsph.model.force_model import ForceModel

        ForceModel.DENSITY_LISTS = False
    over = {
        "integrator.timesteps": args.timesteps,
        "time.t_end": 1e9,
        "output.vtk": False,
        "output.snapshots": False,
    }
    if warpsph.load_scene(args.scene)["initial"]["kind"] == "planets":
        body = {"particles": args.particles}
        over["initial.bodies"] = [body, body]
    else:  # e.g. scenes/evrard.yaml: --particles asked for
        over["initial.particles"] = args.particles
    if args.gravity:
        over["gravity.method"] = args.gravity
    if args.unrelaxed:
        over.update(
            {
                "initial.relax.dynamical_times": 0.0,
                "initial.relax.max_dynamical_times": 0.0,
                "initial.relax.cache": False,
            }
        )
    from warpsph.config.scene import parse_override

    over.update(parse_override(text) for text in args.set)
    sim = Simulation(warpsph.load_scene(args.scene, over))
    integ = sim.integrator
    integ.start()
    integ.step(integ.dt_next)  # loads every kernel (compiled once) before the timing
    seconds, calls = collections.Counter(), collections.Counter()
    launch = wp.launch

    def timed(kernel, *a, **k):
        t = time.perf_counter()
        out = launch(kernel, *a, **k)
        name = getattr(kernel, "key", str(kernel))
        seconds[name] += time.perf_counter() - t
        calls[name] += 1
        return out

    wp.launch = timed
    evaluations = getattr(integ, "particle_evaluations", 0.0)
    wall = time.perf_counter()
    for _ in range(args.blocks):
        integ.step(integ.dt_next)
    wall = time.perf_counter() - wall
    wp.launch = launch
    n = sim.state.count
    per_particle = (
        (integ.particle_evaluations - evaluations) / n if hasattr(integ, "particle_evaluations") else args.blocks
    )
    total = sum(seconds.values())
    print(
        f"{n} particles, {args.timesteps} steps, {args.blocks} blocks: {wall:.2f} s, {per_particle:.2f} "
        f"force evaluations per particle; launches {total:.2f} s"
    )
    density = sum(s for name, s in seconds.items() if name.startswith("pair_pass__density"))
    forces = seconds.get("pair_pass__hydro_forces", 0.0)
    if forces:  # the force pass as the yardstick of a change to the density pass
        print(f"density pass / force pass: {density / forces:.3f}")
    print("| kernel | calls | s | share of the launches |")
    print("|---|---|---|---|")
    for name, s in seconds.most_common(12):
        print(f"| {name} | {calls[name]} | {s:.3f} | {s / total:.1%} |")


if __name__ == "__main__":
    main()
