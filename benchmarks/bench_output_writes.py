"""The writes of one output, side by side with an earlier source tree: a VTK frame of the lab tube
(400 particles, its seven point arrays) and an atomic write of a snapshot's 30 kB.

    python benchmarks/bench_output_writes.py --before /tmp/old     # git archive REV | tar -x -C /tmp/old
    python benchmarks/bench_output_writes.py                       # this tree only

Each tree runs in its own process (``PYTHONPATH`` = the tree), the trees alternated ``--repeats``
times; each process times ``--count`` writes of each kind (fsync deferred, as in a run) and
reports the median wall milliseconds. Printed: the best median of each tree and the ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, tempfile, time
import numpy as np
from warpsph.io import atomic, vtk
count = int(sys.argv[1])
n = 400
rng = np.random.default_rng(0)
point_data = {k: rng.normal(size=n) for k in ("density", "pressure", "internal_energy", "mass", "smoothing_length")}
point_data["velocity"] = rng.normal(size=(n, 3))
point_data["particle_id"] = np.arange(n)
positions = rng.normal(size=(n, 1))
data = bytes(30000)
folder = tempfile.mkdtemp()
defer = atomic.DeferredSync()

def median(write):
    times = []
    for i in range(count):
        t0 = time.perf_counter()
        write(i)
        times.append(time.perf_counter() - t0)
    return sorted(times)[count // 2] * 1e3

print(json.dumps({
    "frame": median(
        lambda i: vtk.write_vtp(f"{folder}/frame_{i:05d}.vtp", positions, point_data, 0.1 * i, defer=defer)
    ),
    "atomic write, 30 kB": median(lambda i: atomic.atomic_write_bytes(f"{folder}/snapshot_{i:05d}.hdf5", data, defer)),
}))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", type=Path, help="a source tree of an earlier revision")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--count", type=int, default=400, help="writes of each kind per process")
    args = ap.parse_args()
    trees = {"this": ROOT}
    if args.before is not None:
        trees["before"] = args.before.resolve()
    results = {label: [] for label in trees}
    for _ in range(args.repeats):
        for label, tree in trees.items():
            proc = subprocess.run(
                [sys.executable, "-c", CHILD, str(args.count)],
                cwd=tree,
                capture_output=True,
                text=True,
                env={**os.environ, "PYTHONPATH": str(tree)},
            )
            if proc.returncode != 0:
                raise SystemExit(proc.stderr[-2000:])
            results[label].append(json.loads(proc.stdout.strip().splitlines()[-1]))
    print(
        f"(load average {os.getloadavg()[0]:.1f}; median ms of {args.count} writes per process, "
        f"best of {args.repeats})\n"
    )
    kinds = list(results["this"][0])
    print("| write | " + " | ".join(trees) + (" | before / this |" if "before" in trees else " |"))
    print("|---|" + "---|" * (len(trees) + ("before" in trees)))
    for kind in kinds:
        best = {label: min(r[kind] for r in runs) for label, runs in results.items()}
        row = f"| {kind} | " + " | ".join(f"{best[label]:.3f}" for label in trees)
        print(row + (f" | {best['before'] / best['this']:.2f}x |" if "before" in trees else " |"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
