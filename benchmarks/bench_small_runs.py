"""Small runs end to end: the lab tube's whole process, its outputs, the 2 x 300 collision and the
tube's gain from a second thread, each side by side with its reference in one run.

    python benchmarks/bench_small_runs.py                  # tube process + outputs + threads
    python benchmarks/bench_small_runs.py --collision      # ... and scenes/collision.yaml with its movie
    python benchmarks/bench_small_runs.py --only tube      # one part: tube | outputs | threads | collision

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


def timed(cmd: list[str], env: dict | None = None) -> tuple[float, float, str]:
    """(wall s, CPU s of the child, stdout) of one process."""
    before = os.times()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env={**os.environ, **(env or {})}, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = os.times()
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return wall, (after.children_user - before.children_user) + (after.children_system - before.children_system), proc.stdout


def load() -> str:
    return "load average %.1f %.1f %.1f" % os.getloadavg()


def part_tube(repeats: int, workdir: Path) -> list[dict]:
    print("## Lab tube (scenes/sod.yaml, 400 particles, 41 outputs): whole process\n")
    print(f"({load()})\n")
    runs = {"warpsph": [], "dense numpy + scipy RK45": [], "import warpsph": [], "import warp": []}
    summaries = []
    timed([PYTHON, "-m", "warpsph", "scenes/sod.yaml", "--out", str(workdir / "warm"), "--overwrite", "--quiet"])  # kernels cached
    for k in range(repeats):
        out = workdir / f"sod{k}"
        runs["warpsph"].append(timed([PYTHON, "-m", "warpsph", "scenes/sod.yaml", "--out", str(out), "--quiet"])[:2])
        summaries.append(json.loads((out / "summary.json").read_text()))
        runs["dense numpy + scipy RK45"].append(timed([PYTHON, "benchmarks/baseline_numpy.py", "400"])[:2])
        runs["import warpsph"].append(timed([PYTHON, "-c", "import warpsph"])[:2])
        runs["import warp"].append(timed([PYTHON, "-c", "import warp"])[:2])
    print("| process | wall s (best) | CPU s (best) | dense / this (wall) |")
    print("|---|---|---|---|")
    dense = min(w for w, _ in runs["dense numpy + scipy RK45"])
    for label, values in runs.items():
        wall, cpu = min(w for w, _ in values), min(c for _, c in values)
        print(f"| {label} | {wall:.3f} | {cpu:.3f} | {dense / wall:.1f}x |")
    best = min(summaries, key=lambda s: s["wall_time_s"]["total"])
    w = best["wall_time_s"]
    print(f"\nwarpsph's own split (best run): start-up {w['startup']:.3f} s, stepping {w['stepping']:.3f} s, "
          f"output {w['output']:.3f} s, run total {w['total']:.3f} s\n")
    return summaries


def part_outputs(summaries: list[dict]) -> None:
    print("## Outputs of the lab tube (400 particles): per output\n")
    print("| run | outputs | output s | ms per output |")
    print("|---|---|---|---|")
    for k, s in enumerate(summaries):
        n_out = round(s["t_end"] / 0.005) + 1
        print(f"| {k} | {n_out} | {s['wall_time_s']['output']:.3f} | {s['wall_time_s']['output'] / n_out * 1e3:.2f} |")
    print()


def part_threads(repeats: int, t_end: float) -> None:
    print(f"## Both cores on the tube: sod_best.yaml, 6400 particles per interface (12 800), t_end {t_end}\n")
    print(f"({load()})\n")
    code = (
        "import json, warpsph; "
        f"s = warpsph.load_scene('scenes/sod_best.yaml', {{'initial.particles': 6400, 'hydro.smoothing.length': {0.01 * 400 / 6400!r}, "
        f"'time.t_end': {t_end!r}, 'time.output_interval': {t_end!r}}}); "
        "r = warpsph.run(s); print(json.dumps(r.summary))"
    )
    stepping = {"1": [], "default": []}
    for _ in range(repeats):
        for label, threads in (("1", {"WARPSPH_THREADS": "1"}), ("default", {})):
            env = {k: v for k, v in os.environ.items() if k != "WARPSPH_THREADS"}
            proc = subprocess.run([PYTHON, "-c", code], cwd=ROOT, env={**env, **threads}, capture_output=True, text=True)
            if proc.returncode != 0:
                raise SystemExit(proc.stderr[-2000:])
            summary = json.loads(proc.stdout.strip().splitlines()[-1])
            stepping[label].append((summary["wall_time_s"]["stepping"], summary["steps"]))
    one, two = min(s for s, _ in stepping["1"]), min(s for s, _ in stepping["default"])
    steps = stepping["1"][0][1]
    print("| threads | stepping s (best) | ms per step | speed-up |")
    print("|---|---|---|---|")
    print(f"| 1 (WARPSPH_THREADS=1) | {one:.3f} | {one / steps * 1e3:.3f} | 1 |")
    print(f"| default ({os.cpu_count()} cores) | {two:.3f} | {two / steps * 1e3:.3f} | {one / two:.2f}x |")
    print(f"\nall runs (s): 1 thread {[round(s, 3) for s, _ in stepping['1']]}, default {[round(s, 3) for s, _ in stepping['default']]}\n")


def part_collision(workdir: Path) -> None:
    print("## scenes/collision.yaml (2 x 300 particles, direct gravity, movie): whole process\n")
    print(f"({load()})\n")
    out = workdir / "collision"
    wall, cpu, _ = timed([PYTHON, "-m", "warpsph", "scenes/collision.yaml", "--out", str(out), "--quiet"])
    s = json.loads((out / "summary.json").read_text())
    w = s["wall_time_s"]
    print("| process wall s | CPU s | start-up s | stepping s | steps | ms per step | output s | after the run (plots, movie) s |")
    print("|---|---|---|---|---|---|---|---|")
    print(f"| {wall:.1f} | {cpu:.1f} | {w['startup']:.2f} | {w['stepping']:.2f} | {s['steps']} | {w['stepping'] / s['steps'] * 1e3:.2f} | {w['output']:.2f} | {wall - w['total']:.1f} |")
    print(f"\nmovie: {(out / 'movie.mp4').is_file()}, stills: {len(list((out / 'stills').glob('*.png')))}\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", choices=["tube", "outputs", "threads", "collision"], help="one part only")
    ap.add_argument("--collision", action="store_true", help="also run scenes/collision.yaml (minutes)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--tube-t-end", type=float, default=0.02, help="simulated time of the 12 800-particle tube runs")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_small_") as tmp:
        workdir = Path(tmp)
        if args.only in (None, "tube", "outputs"):
            summaries = part_tube(args.repeats, workdir)
            part_outputs(summaries)
        if args.only in (None, "threads"):
            part_threads(args.repeats, args.tube_t_end)
        if args.only == "collision" or args.collision:
            part_collision(workdir)
    return 0


if __name__ == "__main__":
    sys.exit(main())
