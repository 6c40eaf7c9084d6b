"""Benchmark (not a test): where a captured step's time goes on a CPU, measured so that a loaded
machine does not blur it: the CPU time of every segment of the step graph, and of every thread's
share of the split segments.

    python benchmarks/bench_step_parts.py                   # the 12 800-particle tube and the 2 x 300 collision
    python benchmarks/bench_step_parts.py --only tube       # one of them: tube | collision
    python benchmarks/bench_step_parts.py --before /tmp/old # ... also for the source tree at /tmp/old
    python benchmarks/bench_step_parts.py --gravity         # the collision's direct gravity sum, pair by pair
    python benchmarks/bench_step_parts.py --outputs [--before /tmp/old]   # CPU time of the lab tube's outputs

A step replayed as a parallel.Program is a sequence of serial graphs (run on the calling thread)
and split segments (one graph per thread, side by side). Each is timed with ``time.thread_time``
on the thread that runs it, which counts the thread's own CPU time only, not the time it waits
for a core. From those:

* one thread: the sum over all segments (the step launched as one part per segment);
* two threads, critical path: the serial graphs plus, for every split segment, its slowest part,
  plus one hand-off per split segment (``--handoff`` us, what benchmarks/bench_threads.py measures
  on an idle machine: the round trip to the worker thread);
* the serial share: the serial graphs over the one-thread sum, and the speed-up the critical
  path allows.

``--outputs``: the lab tube's 41 outputs (frame, snapshot, diagnostics row), each timed with
``time.thread_time`` around the output writer, and the host copy and diagnostics before it.

``--gravity``: the collision's direct sum (kernels/gravity.gravity_direct, one thread) against a
copy that takes every pair as a far one (one float64 sqrt and division each; the softened near
pairs, within 2 max(h_i, h_j), skipped): the cost per far pair and what the near pairs add.

On an idle machine the wall times match these; under load the wall times say more about the
other jobs than about the code (docs/performance-small-runs.md).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
import warp as wp
wp.config.quiet = True
import warpsph
from warpsph.model import parallel
from warpsph.run import Simulation

scene_name, steps, warm = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
if scene_name == "tube":
    scene = warpsph.load_scene("scenes/sod_best.yaml", {"initial.particles": 6400,
                                                        "hydro.smoothing.length": 0.01 * 400 / 6400,
                                                        "time.t_end": 0.02, "time.output_interval": 0.02})
else:
    scene = warpsph.load_scene("scenes/collision.yaml")
sim = Simulation(scene, "cpu")
it = sim.integrator
it.start()
for _ in range(warm):  # into the run (the collision's planets from their relaxed start)
    it.step(it.dt_next)
times = {"serial": 0.0, "split_max": 0.0, "split_sum": 0.0, "segments": 0}

def timed(call):
    t0 = time.thread_time()
    call()
    return time.thread_time() - t0

def replay(self):
    for kind, graph in self.segments:
        if kind == "serial":
            times["serial"] += timed(lambda: wp.capture_launch(graph))
        else:
            futures = [self.launcher._pool.submit(timed, lambda g=g: wp.capture_launch(g)) for g in graph[1:]]
            parts = [timed(lambda: wp.capture_launch(graph[0]))] + [f.result() for f in futures]
            times["split_max"] += max(parts)
            times["split_sum"] += sum(parts)
            times["segments"] += 1

parallel.Program.replay = replay
sim.model.launcher.use_threads(2)
it.graphs.graphs.clear()
it.graphs.warm.clear()
for _ in range(3):  # run, capture, replay once
    it.step(it.dt_next)
for key in times:
    times[key] = 0
for _ in range(steps):
    it.step(it.dt_next)
print(json.dumps({k: v / steps for k, v in times.items()}))
"""


def gravity() -> None:
    """The direct sum of the collision 20 steps in, against every pair taken as a far one (in
    this process, one thread)."""
    import numpy as np
    import warp as wp

    wp.config.quiet = True
    os.environ["WARPSPH_THREADS"] = "1"
    sys.path.insert(0, str(ROOT))
    import warpsph
    from warpsph.run import Simulation

    @wp.kernel
    def far_pairs_only(
        points: wp.array(dtype=wp.vec3d),
        mass: wp.array(dtype=wp.float64),
        n: int,
        potential: wp.array(dtype=wp.float64),
    ):
        i = wp.tid()
        xi = points[i]
        acc = wp.vec3d(0.0, 0.0, 0.0)
        pot = wp.float64(0.0)
        for j in range(n):
            if j != i:
                dx = xi - points[j]
                inv_r = wp.float64(1.0) / wp.sqrt(wp.dot(dx, dx))
                pot -= mass[j] * inv_r
                acc -= (mass[j] * inv_r * inv_r * inv_r) * dx
        potential[i] = pot + acc[0]

    sim = Simulation(warpsph.load_scene(ROOT / "scenes" / "collision.yaml"), "cpu")
    it = sim.integrator
    it.start()
    for _ in range(20):
        it.step(it.dt_next)
    st, g, n = sim.state, sim.model.gravity, sim.state.count
    pot, F = wp.zeros(n, dtype=wp.float64), wp.zeros_like(st.F)

    def best(call, repeats=30):
        call()
        times = []
        for _ in range(repeats):
            t0 = time.thread_time()
            call()
            times.append(time.thread_time() - t0)
        return min(times)

    full = best(lambda: g.accumulate(F))
    far = best(lambda: wp.launch(far_pairs_only, dim=n, inputs=[st.points, st.mass, n, pot]))
    x, h = st.points.numpy(), st.smoothing_length.numpy()
    r = np.linalg.norm(x[:, None] - x[None], axis=-1)
    near, pairs = int((r < 2.0 * np.maximum(h[:, None], h[None])).sum() - n), n * (n - 1)
    far_pair = far / pairs
    near_extra = (full - far_pair * pairs) / near
    print(
        f"direct gravity, {n} particles, one thread (CPU time, best of 30): {full * 1e3:.2f} ms per evaluation, "
        f"{pairs:,} pairs of which {near:,} ({near / pairs:.0%}) near"
    )
    print(
        f"  every pair as a far one: {far * 1e3:.2f} ms = {far_pair * 1e9:.1f} ns per pair; "
        f"a near pair costs {near_extra * 1e9:.0f} ns more (the near test included)"
    )


OUTPUTS = r"""
import importlib, json, shutil, sys, tempfile, time
import warp as wp
wp.config.quiet = True
import warpsph
from warpsph.io import outputs
run = importlib.import_module("warpsph.run")
times = {"write": [], "host copy + diagnostics": []}

def timed(obj, name, label):
    original = getattr(obj, name)
    def call(*a, **k):
        t0 = time.thread_time()
        result = original(*a, **k)
        times[label].append(time.thread_time() - t0)
        return result
    setattr(obj, name, call)

timed(outputs.OutputWriter, "write", "write")
timed(run.Simulation, "host_particles", "host copy + diagnostics")
timed(run.Simulation, "diagnostics_now", "host copy + diagnostics")
out = tempfile.mkdtemp()
try:
    warpsph.run(warpsph.load_scene("scenes/sod.yaml"), out_dir=out + "/run")
finally:
    shutil.rmtree(out)
print(json.dumps(times))
"""


def outputs(tree: Path, repeats: int) -> dict:
    """CPU ms of the lab tube's outputs (best of ``repeats`` runs): the first, the median of the
    rest, the mean over all (writer), and the host copy + diagnostics per output."""
    env = {
        **os.environ,
        "PYTHONPATH": str(tree),
        "WARP_CACHE_PATH": os.environ.get("WARP_CACHE_PATH", str(ROOT / ".warp_cache")),
    }
    runs = []
    for _ in range(repeats):
        proc = subprocess.run([sys.executable, "-c", OUTPUTS], cwd=tree, env=env, capture_output=True, text=True)
        if proc.returncode != 0:
            raise SystemExit(proc.stderr[-2000:])
        runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    best = min(runs, key=lambda r: sum(r["write"]))
    write = sorted(best["write"][1:])
    prep = best["host copy + diagnostics"]
    return {
        "count": len(best["write"]),
        "first": best["write"][0] * 1e3,
        "rest": write[len(write) // 2] * 1e3,
        "mean": sum(best["write"]) / len(best["write"]) * 1e3,
        "prep": sum(prep) / len(best["write"]) * 1e3,
    }


def measure(tree: Path, scene: str, steps: int, warm: int) -> dict:
    env = {
        **os.environ,
        "PYTHONPATH": str(tree),
        "WARPSPH_THREADS": "2",
        "WARP_CACHE_PATH": os.environ.get("WARP_CACHE_PATH", str(ROOT / ".warp_cache")),
    }
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, scene, str(steps), str(warm)], cwd=tree, env=env, capture_output=True, text=True
    )
    if proc.returncode != 0:
        raise SystemExit(proc.stderr[-2000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", choices=["tube", "collision"])
    p.add_argument("--before", type=Path, help="also measure the source tree at this path")
    p.add_argument("--steps", type=int, default=60)
    p.add_argument("--repeats", type=int, default=2, help="best of this many runs per tree")
    p.add_argument(
        "--handoff", type=float, default=60.0, help="us per split segment on an idle machine (bench_threads.py)"
    )
    p.add_argument("--gravity", action="store_true", help="only the direct gravity sum's cost per pair")
    p.add_argument("--outputs", action="store_true", help="only the CPU time of the lab tube's outputs")
    args = p.parse_args()
    if args.gravity:
        gravity()
        return 0
    if args.outputs:
        trees = {"now": ROOT} if args.before is None else {"before": args.before.resolve(), "now": ROOT}
        print(
            f"(load average {os.getloadavg()[0]:.1f}; lab tube, scenes/sod.yaml: CPU ms per output, "
            f"best of {args.repeats} runs)\n"
        )
        print(
            "| code | outputs | first | each later one (median) | mean over the run | + host copy and diagnostics | "
            "per output in all |"
        )
        print("|---|---|---|---|---|---|---|")
        for label, tree in trees.items():
            o = outputs(tree, args.repeats)
            print(
                f"| {label} | {o['count']} | {o['first']:.1f} | {o['rest']:.2f} | {o['mean']:.2f} | {o['prep']:.2f} "
                f"| {o['mean'] + o['prep']:.2f} |"
            )
        return 0
    trees = {"now": ROOT} if args.before is None else {"before": args.before.resolve(), "now": ROOT}
    scenes = [args.only] if args.only else ["tube", "collision"]
    print(
        f"(load average {os.getloadavg()[0]:.1f}; CPU ms per step, best of {args.repeats} runs of {args.steps} steps)\n"
    )
    print(
        "| scene | code | one thread | serial | split, sum of parts | split segments | two threads, "
        "critical path | serial share | speed-up bound |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for scene in scenes:
        warm = 20 if scene == "collision" else 5
        for label, tree in trees.items():
            runs = [measure(tree, scene, args.steps, warm) for _ in range(args.repeats)]
            best = min(runs, key=lambda r: r["serial"] + r["split_sum"])
            one = (best["serial"] + best["split_sum"]) * 1e3
            path = (best["serial"] + best["split_max"]) * 1e3 + best["segments"] * args.handoff * 1e-3
            serial = best["serial"] * 1e3
            print(
                f"| {scene} | {label} | {one:.2f} | {serial:.2f} | {best['split_sum'] * 1e3:.2f} "
                f"| {best['segments']:.0f} | {path:.2f} | {serial / one:.0%} | {one / path:.2f}x |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
