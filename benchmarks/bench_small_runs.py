"""Small runs end to end: the lab tube's whole process, its outputs, the 2 x 300 collision and the
tube's gain from a second thread, each side by side with its reference in one run.

    python benchmarks/bench_small_runs.py                  # tube process + outputs + threads
    python benchmarks/bench_small_runs.py --collision      # ... and scenes/collision.yaml with its movie
    python benchmarks/bench_small_runs.py --only tube      # one part: tube | outputs | threads | collision
    python benchmarks/bench_small_runs.py --before /tmp/old   # ... each warpsph figure also for the source
                                                              # tree at /tmp/old (git archive REV | tar -x -C /tmp/old),
                                                              # the two alternated in one run

Parts:

* tube: ``python -m warpsph scenes/sod.yaml --out X`` as a whole process (interpreter start,
  imports, set-up, 44 RK45 steps, 41 outputs, summary), against the report's dense-numpy +
  scipy RK45 approach as a whole process (``python benchmarks/baseline_numpy.py 400``), the two
  alternated ``--repeats`` times; wall and CPU (user + system) seconds, best of the repeats.
  Also the import of ``warpsph`` alone and of ``warp`` alone (the floor under every run).
* outputs: milliseconds per output of the lab tube at 400 particles (frame, snapshot,
  diagnostics row; what a run's ``output`` wall time holds), from the summary of those runs,
  and the final batch fsync.
* threads: ``scenes/sod_best.yaml`` at 6400 particles per interface (12 800 in the periodic box)
  for ``--tube-t-end`` of simulated time, ``WARPSPH_THREADS=1`` against the default, alternated;
  stepping seconds and their ratio.
* collision: ``python -m warpsph scenes/collision.yaml --out X`` (2 x 300 particles, direct
  gravity, movie and stills at the end): the summary's start-up / stepping / output split,
  the render time and the whole process.

The machine is shared: every figure is a best of repeats taken alternately, and the load
average is printed with them.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable


def timed(cmd: list[str], env: dict | None = None, tree: Path = ROOT) -> tuple[float, float, str]:
    """(wall s, CPU s of the child, stdout) of one process running the warpsph of ``tree``."""
    before = os.times()
    t0 = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": str(tree), **(env or {})}
    proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = os.times()
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return (
        wall,
        (after.children_user - before.children_user) + (after.children_system - before.children_system),
        proc.stdout,
    )


def load() -> str:
    return "load average %.1f %.1f %.1f" % os.getloadavg()


def part_tube(repeats: int, workdir: Path, trees: dict) -> dict:
    print("## Lab tube (scenes/sod.yaml, 400 particles, 41 outputs): whole process\n")
    print(f"({load()})\n")
    runs = {f"warpsph ({label})": [] for label in trees}
    runs.update({"dense numpy + scipy RK45": [], "import warpsph": [], "import warp": []})
    summaries = {label: [] for label in trees}
    for label, tree in trees.items():  # kernels compiled and cached before the timed runs
        timed(
            [PYTHON, "-m", "warpsph", "scenes/sod.yaml", "--out", str(workdir / f"warm_{label}"), "--quiet"], tree=tree
        )
    for k in range(repeats):
        for label, tree in trees.items():
            out = workdir / f"sod_{label}_{k}"
            runs[f"warpsph ({label})"].append(
                timed([PYTHON, "-m", "warpsph", "scenes/sod.yaml", "--out", str(out), "--quiet"], tree=tree)[:2]
            )
            summaries[label].append(json.loads((out / "summary.json").read_text()))
        runs["dense numpy + scipy RK45"].append(timed([PYTHON, "benchmarks/baseline_numpy.py", "400"])[:2])
        runs["import warpsph"].append(timed([PYTHON, "-c", "import warpsph"])[:2])
        runs["import warp"].append(timed([PYTHON, "-c", "import warp"])[:2])
    print("| process | wall s (best) | CPU s (best) | dense / this (wall) |")
    print("|---|---|---|---|")
    dense = min(w for w, _ in runs["dense numpy + scipy RK45"])
    for label, values in runs.items():
        wall, cpu = min(w for w, _ in values), min(c for _, c in values)
        print(f"| {label} | {wall:.3f} | {cpu:.3f} | {dense / wall:.1f}x |")
    print()
    for label, runs_of_tree in summaries.items():
        best = min(runs_of_tree, key=lambda s: s["wall_time_s"]["total"])
        w = best["wall_time_s"]
        print(
            f"warpsph ({label}), its own split (best run): start-up {w['startup']:.3f} s, "
            f"stepping {w['stepping']:.3f} s, output {w['output']:.3f} s, run total {w['total']:.3f} s"
        )
    print()
    return summaries


def part_outputs(summaries: dict) -> None:
    print("## Outputs of the lab tube (400 particles): per output (frame, snapshot, diagnostics row)\n")
    print("| code | outputs | output s (best) | ms per output (best) | ms per output (all runs) |")
    print("|---|---|---|---|---|")
    for label, runs_of_tree in summaries.items():
        n_out = round(runs_of_tree[0]["t_end"] / 0.005) + 1
        per = [s["wall_time_s"]["output"] / n_out * 1e3 for s in runs_of_tree]
        print(
            f"| warpsph ({label}) | {n_out} | {min(per) * n_out / 1e3:.3f} | {min(per):.2f} "
            f"| {', '.join(f'{p:.1f}' for p in per)} |"
        )
    print()


def part_threads(repeats: int, t_end: float, trees: dict) -> None:
    print(f"## Both cores on the tube: sod_best.yaml, 6400 particles per interface (12 800), t_end {t_end}\n")
    print(f"({load()})\n")
    code = (
        "import json, warpsph; s = warpsph.load_scene('scenes/sod_best.yaml', {'initial.particles': 6400, "
        f"'hydro.smoothing.length': {0.01 * 400 / 6400!r}, 'time.t_end': {t_end!r}, "
        f"'time.output_interval': {t_end!r}}}); r = warpsph.run(s); print(json.dumps(r.summary))"
    )
    stepping = {(label, threads): [] for label in trees for threads in ("1", "default")}
    for _ in range(repeats):
        for label, tree in trees.items():
            for threads, extra in (("1", {"WARPSPH_THREADS": "1"}), ("default", {})):
                env = {k: v for k, v in os.environ.items() if k != "WARPSPH_THREADS"}
                proc = subprocess.run(
                    [PYTHON, "-c", code],
                    cwd=tree,
                    env={**env, "PYTHONPATH": str(tree), **extra},
                    capture_output=True,
                    text=True,
                )
                if proc.returncode != 0:
                    raise SystemExit(proc.stderr[-2000:])
                summary = json.loads(proc.stdout.strip().splitlines()[-1])
                stepping[(label, threads)].append((summary["wall_time_s"]["stepping"], summary["steps"]))
    print("| code | threads | stepping s (best) | ms per step | speed-up | all runs s |")
    print("|---|---|---|---|---|---|")
    for label in trees:
        one = min(s for s, _ in stepping[(label, "1")])
        steps = stepping[(label, "1")][0][1]
        for threads in ("1", "default"):
            best = min(s for s, _ in stepping[(label, threads)])
            name = "1 (WARPSPH_THREADS=1)" if threads == "1" else f"default ({os.cpu_count()} cores)"
            runs = ", ".join(f"{s:.2f}" for s, _ in stepping[(label, threads)])
            print(
                f"| warpsph ({label}) | {name} | {best:.3f} | {best / steps * 1e3:.3f} | {one / best:.2f}x | {runs} |"
            )
    print()


def part_collision(workdir: Path, trees: dict) -> None:
    print("## scenes/collision.yaml (2 x 300 particles, direct gravity, movie): whole process\n")
    print(f"({load()})\n")
    print(
        "| code | process wall s | CPU s | start-up s | stepping s | steps | ms per step | output s | after the run "
        "(plot, movie) s | movie |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, tree in trees.items():
        out = workdir / f"collision_{label}"
        wall, cpu, _ = timed(
            [PYTHON, "-m", "warpsph", "scenes/collision.yaml", "--out", str(out), "--quiet"], tree=tree
        )
        s = json.loads((out / "summary.json").read_text())
        w = s["wall_time_s"]
        movie = (out / "movie.mp4").is_file() and len(list((out / "stills").glob("*.png")))
        print(
            f"| warpsph ({label}) | {wall:.1f} | {cpu:.1f} | {w['startup']:.2f} | {w['stepping']:.2f} "
            f"| {s['steps']} | {w['stepping'] / s['steps'] * 1e3:.2f} | {w['output']:.2f} | {wall - w['total']:.1f} "
            f"| {'yes' if movie else 'no'} |"
        )
        sys.stdout.flush()
    print()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", choices=["tube", "outputs", "threads", "collision"], help="one part only")
    ap.add_argument("--collision", action="store_true", help="also run scenes/collision.yaml (minutes)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--tube-t-end", type=float, default=0.02, help="simulated time of the 12 800-particle tube runs")
    ap.add_argument("--before", type=Path, help="a source tree of an earlier revision, timed alternately with this one")
    args = ap.parse_args()
    trees = {"this": ROOT}
    if args.before is not None:
        trees["before"] = args.before.resolve()
    with tempfile.TemporaryDirectory(prefix="bench_small_") as tmp:
        workdir = Path(tmp)
        if args.only in (None, "tube", "outputs"):
            summaries = part_tube(args.repeats, workdir, trees)
            part_outputs(summaries)
            sys.stdout.flush()
        if args.only in (None, "threads"):
            part_threads(args.repeats, args.tube_t_end, trees)
            sys.stdout.flush()
        if args.only == "collision" or args.collision:
            part_collision(workdir, trees)
    return 0


if __name__ == "__main__":
    sys.exit(main())
