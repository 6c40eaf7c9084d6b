"""Benchmark (not a test): the cost of splitting a launch over host threads (parallel.py).

    python benchmarks/bench_threads.py [--repeat 2000]

1. The hand-off: one round trip to the Launcher's worker thread with nothing to do (what every
   split phase of a captured step pays on top of its kernels).
2. A split phase side by side against one launch: the lab tube's density pass (scenes/sod.yaml,
   h = 0.01 * 400 / N) at N = 400, 2048 and 20 000, replayed as captured graphs, on 1 and on
   every available thread, with the gain; below parallel.SPLIT_ABOVE a simulation does not split.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=2000)
    args = p.parse_args()
    os.environ.setdefault("WARP_CACHE_PATH", str(ROOT / ".warp_cache"))
    import warp as wp

    wp.config.quiet = True
    import warpsph
    from warpsph.model.parallel import Launcher, available_threads

    threads = available_threads()
    if threads < 2:
        print("one thread available: nothing to compare")
        return 0
    launcher = Launcher("cpu", 1 << 20, threads=threads)
    t0 = time.perf_counter()
    for _ in range(args.repeat):
        launcher._side_by_side([lambda: None] * threads)
    handoff = (time.perf_counter() - t0) / args.repeat
    print(f"{threads} threads; hand-off per split phase (nothing to do): {handoff * 1e6:.0f} us")
    print("| N | density pass, 1 thread | split over all | gain |")
    print("|---|---|---|---|")
    for n in (400, 2048, 20000):
        scene = warpsph.load_scene(
            ROOT / "scenes" / "sod.yaml", {"initial.particles": n, "hydro.smoothing.length": 0.01 * 400 / n}
        )
        sim = warpsph.Simulation(scene)
        model, st = sim.model, sim.state
        model.rhs(st.Y, st.F)
        nb, (dens, _, _) = model.neighbour_struct(), model.pair_contexts(st.Y)
        times = {}
        for parts in (1, threads):
            split = Launcher("cpu", n, threads=parts)

            def launches(split=split):
                split.split(
                    "density",
                    lambda part, k, dim: wp.launch(model.kernels.density, dim=dim, inputs=[part, k, n, nb, dens]),
                )

            launches()
            launches()
            program = split.capture(launches)
            program.replay()
            wp.synchronize()
            reps = max(20, 200000 // n)
            t0 = time.perf_counter()
            for _ in range(reps):
                program.replay()
            wp.synchronize()
            times[parts] = (time.perf_counter() - t0) / reps
        print(
            f"| {n} | {times[1] * 1e6:.0f} us | {times[threads] * 1e6:.0f} us | {times[1] / times[threads]:.2f}x |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
