"""Benchmark (not a test): peak memory per particle, the figure behind preflight.BYTES_PER_PARTICLE.

    python benchmarks/bench_memory.py tube rk45 400000
    python benchmarks/bench_memory.py planet tree 100000

Builds one simulation (a lab tube with h = 0.01 * 400 / N, or the lab planet as an unrelaxed
polytrope with tree gravity), takes two steps and an output's host copy and diagnostics, and
prints the growth of the peak resident set (ru_maxrss) over the process after import, divided by
N. It includes the loaded kernel modules (some tens of MB), so small N overstate it.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("kind", choices=("tube", "planet"))
    p.add_argument("method", help="integrator.method (tube) or gravity.method (planet)")
    p.add_argument("particles", type=int)
    args = p.parse_args()
    os.environ.setdefault("WARP_CACHE_PATH", str(ROOT / ".warp_cache"))
    import warpsph
    from warpsph.config.preflight import BYTES_PER_PARTICLE
    from warpsph.run import Simulation

    n = args.particles
    base_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    if args.kind == "tube":
        overrides = {"initial.particles": n, "hydro.smoothing.length": 0.01 * 400 / n, "integrator.method": args.method}
        scene = warpsph.load_scene(ROOT / "scenes" / "sod.yaml", overrides)
    else:
        overrides = {
            "initial.bodies": [{"particles": n}],
            "initial.relax.dynamical_times": 0,
            "initial.relax.cache": False,
            "gravity.method": args.method,
        }
        scene = warpsph.load_scene(ROOT / "scenes" / "planet.yaml", overrides)
    sim = Simulation(scene)
    sim.integrator.start()
    for _ in range(2):
        sim.integrator.step(sim.integrator.dt_next)
    sim.diagnostics_now(sim.host_particles())
    grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base_kib) * 1024
    print(
        f"{args.kind} ({args.method}), {n} particles: {grown / n:.0f} bytes per particle at peak "
        f"(preflight estimate for {scene.dimension}-D: {BYTES_PER_PARTICLE[scene.dimension]})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
