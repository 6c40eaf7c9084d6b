"""Where the time of a step goes, per particle update: active-proportional and N-proportional work.

    python benchmarks/profile_steps.py scenes/evrard.yaml --set initial.particles=10000 --t-start 0.9 --span 0.02
    python benchmarks/profile_steps.py scenes/collision.yaml \
        --set 'initial.bodies=[{particles: 3000}, {particles: 3000}]' --t-start 3000 --span 500

Runs the scene twice, in two processes, once with global and once with individual time steps
(``--modes``), each on one thread (WARPSPH_THREADS=1) and without captured graphs
(WARPSPH_NO_GRAPHS=1), so every Warp launch can be timed on its own. Each run first steps to
``--t-start`` (untimed; the state there is the same physics for both modes up to their step
errors; the neighbour grid is refitted at every output time, as in a run), then times every
launch, every hash-grid build and the host time around them over the next ``--span`` of
simulated time. The launches are classed as

* pair passes (``pair_pass__*``: density, gradients, forces, limiter, pair kicks): their threads
  skip the inactive particles, so their cost should follow the active ones;
* gravity (direct sum, tree build and walks);
* rows (every other kernel: drifts, predictions, kicks, EOS, reductions): one thread per
  particle, all N of them, active or not;
* grid (wp.HashGrid.build and the cell-order copies' builds: all N);
* host (wall time outside the launches: Python, the per-substep reads of the reducer).

and printed per particle update (a particle's force evaluation: N per global step, the active
count per substep), with the ratio individual / global per class. Timings on one thread with no
graphs are not a run's wall time; they say where a change would pay.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _classify(name: str) -> str:
    if name.startswith("pair_pass__"):
        return "pair passes"
    if "gravity" in name or "tree" in name or name in ("bbox_chunks", "bbox_final", "morton_codes"):
        return "gravity"
    return "rows"


def profile(scene_path: str, overrides: dict, mode: str, t_start: float, span: float) -> dict:
    """One run in this process (the environment is set by main)."""
    sys.path.insert(0, str(ROOT))
    import warp as wp

    import warpsph
    from warpsph.run import Simulation

    over = {**overrides, "integrator.timesteps": mode, "time.t_end": 1e30, "output.vtk": False}
    over["output.snapshots"] = False
    sim = Simulation(warpsph.load_scene(scene_path, over))
    integ, units = sim.integrator, sim.units
    integ.start()
    t = 0.0
    t0, t1 = t_start / units.time, (t_start + span) / units.time
    # the grid is refitted at every output time, as a run's stepper does (stepper.refit_at_outputs):
    # the cell follows the particles' h
    interval = sim.scene["time"]["output_interval"] / units.time
    next_refit = [interval]

    def step() -> float:
        dt, _ = integ.step(integ.dt_next)
        if t + dt >= next_refit[0]:
            sim.model.refit_grid()
            while next_refit[0] <= t + dt:
                next_refit[0] += interval
        return dt

    while t < t0:  # untimed: to the start of the profile (every kernel loaded on the way)
        t += step()
    seconds, calls = collections.Counter(), collections.Counter()
    launch, build = wp.launch, wp.HashGrid.build
    sort = wp.utils.radix_sort_pairs

    def timed_launch(kernel, *a, **k):
        start = time.perf_counter()
        out = launch(kernel, *a, **k)
        seconds[getattr(kernel, "key", str(kernel))] += time.perf_counter() - start
        calls[getattr(kernel, "key", str(kernel))] += 1
        return out

    def timed_build(self, *a, **k):
        start = time.perf_counter()
        out = build(self, *a, **k)
        seconds["HashGrid.build"] += time.perf_counter() - start
        calls["HashGrid.build"] += 1
        return out

    def timed_sort(*a, **k):
        start = time.perf_counter()
        out = sort(*a, **k)
        seconds["tree radix sort"] += time.perf_counter() - start
        calls["tree radix sort"] += 1
        return out

    wp.launch, wp.HashGrid.build, wp.utils.radix_sort_pairs = timed_launch, timed_build, timed_sort
    n = sim.state.count
    updates0 = getattr(integ, "particle_evaluations", None)
    substeps0 = getattr(integ, "substeps", 0)
    steps = 0
    wall = time.perf_counter()
    while t < t1:
        t += step()
        steps += 1
    wall = time.perf_counter() - wall
    wp.launch, wp.HashGrid.build, wp.utils.radix_sort_pairs = launch, build, sort
    updates = (integ.particle_evaluations - updates0) if updates0 is not None else n * steps
    by_class = collections.Counter()
    for name, s in seconds.items():
        by_class["grid" if name == "HashGrid.build" else _classify(name)] += s
    by_class["host"] = wall - sum(seconds.values())
    return {
        "mode": mode,
        "particles": n,
        "steps": steps,
        "substeps": getattr(integ, "substeps", substeps0 + steps) - substeps0,
        "simulated": (t - t0) * units.time,
        "wall": wall,
        "updates": float(updates),
        "classes": dict(by_class),
        "kernels": {k: [seconds[k], calls[k]] for k in seconds},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene override (repeatable)")
    ap.add_argument("--t-start", type=float, default=0.0, help="simulated time to reach before the profile")
    ap.add_argument("--span", type=float, default=None, help="simulated time profiled (default: 2 output intervals)")
    ap.add_argument("--modes", default="global,individual")
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from warpsph.config.scene import load_scene, parse_override

    overrides = dict(parse_override(s) for s in args.set)
    if args.child:
        print(json.dumps(profile(args.scene, overrides, args.child, args.t_start, args.span)))
        return
    span = args.span if args.span is not None else 2 * load_scene(args.scene, overrides)["time"]["output_interval"]
    env = {**os.environ, "WARPSPH_THREADS": "1", "WARPSPH_NO_GRAPHS": "1"}
    results = {}
    for mode in args.modes.split(","):
        cmd = [sys.executable, __file__, args.scene, "--t-start", str(args.t_start), "--span", str(span)]
        cmd += [x for s in args.set for x in ("--set", s)] + ["--child", mode]
        out = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"{mode}: {out.stderr.strip().splitlines()[-1] if out.stderr.strip() else out.returncode}")
        results[mode] = json.loads(out.stdout.strip().splitlines()[-1])
    first = next(iter(results.values()))
    print(
        f"{args.scene} {' '.join(args.set)}: {first['particles']} particles, t = {args.t_start:g} .. "
        f"{args.t_start + span:g}, one thread, no graphs (load average {os.getloadavg()[0]:.1f})"
    )
    print()
    print(
        "| mode | steps | substeps | updates / particle | wall s | "
        + " | ".join(f"{c} µs/update" for c in ("pair passes", "gravity", "rows", "grid", "host"))
        + " | all µs/update |"
    )
    print("|---" * 11 + "|")
    for mode, r in results.items():
        classes = ("pair passes", "gravity", "rows", "grid", "host")
        per = {c: 1e6 * r["classes"].get(c, 0.0) / r["updates"] for c in classes}
        print(
            f"| {mode} | {r['steps']} | {r['substeps']} | {r['updates'] / r['particles']:.2f} | {r['wall']:.2f} | "
            + " | ".join(f"{v:.2f}" for v in per.values())
            + f" | {1e6 * r['wall'] / r['updates']:.2f} |"
        )
    print()
    for mode, r in results.items():
        print(f"{mode}: the kernels by time (s, calls)")
        ranked = sorted(r["kernels"].items(), key=lambda kv: -kv[1][0])[:14]
        for name, (s, c) in ranked:
            print(f"  {s:8.3f}  {c:6d}  {name}")
    if {"global", "individual"} <= set(results):
        g, i = results["global"], results["individual"]
        print()
        print(
            f"individual / global: wall {i['wall'] / g['wall']:.2f}, updates {i['updates'] / g['updates']:.2f}, "
            f"cost per update {(i['wall'] / i['updates']) / (g['wall'] / g['updates']):.2f}"
        )


if __name__ == "__main__":
    main()
