"""Reading a run's frames for the map movie: VTK frames against HDF5 snapshots (not a test).

For an output folder holding both (a run with output.vtk and output.snapshots, the default),
reads every frame as the map movie does (positions, mass, smoothing_length, body) once from
the VTK frames and once from the snapshots, alternating the order over --repeat rounds, side
by side in this run; prints the median wall seconds per frame of each and their ratio, and
checks that both hold the same values.

    python benchmarks/bench_frame_reading.py [--out out/collision] [--repeat 3]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from render.output import RunOutput  # noqa: E402

NEED = ("mass", "smoothing_length", "body")


def read_all(run: RunOutput) -> list:
    return [run.read_frame(i, NEED) for i in range(len(run.frames))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/collision", help="output folder with frames.pvd and snapshots/")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    out = Path(args.out)
    with tempfile.TemporaryDirectory() as tmp:  # the snapshots alone, as a run without VTK frames leaves them
        snap_dir = Path(tmp) / "run"
        shutil.copytree(out, snap_dir, ignore=shutil.ignore_patterns("frames", "frames.pvd", "maps", "stills", "*.mp4"))
        times = {"vtk": [], "snapshots": []}
        for k in range(args.repeat):
            order = ("vtk", "snapshots") if k % 2 == 0 else ("snapshots", "vtk")
            for name in order:
                run = RunOutput(out if name == "vtk" else snap_dir)  # afresh: the frame list is read too
                start = time.perf_counter()
                n = len(run.frames)
                frames = read_all(run)
                times[name].append(time.perf_counter() - start)
                if name == "vtk":
                    vtk_frames = frames
                else:
                    snap_frames = frames
        worst = max(float(np.max(np.abs(a.points - b.points))) for a, b in zip(vtk_frames, snap_frames, strict=True))
        same = all(
            np.array_equal(a.arrays[q], b.arrays[q]) for a, b in zip(vtk_frames, snap_frames, strict=True) for q in NEED
        )
    med = {k: float(np.median(v)) for k, v in times.items()}
    print(f"{out}: {n} frames of {len(vtk_frames[0])} particles, median of {args.repeat}")
    for k, v in med.items():
        print(f"  {k:10s} {v:7.3f} s  ({1e3 * v / n:6.2f} ms per frame)")
    print(
        f"  snapshots / vtk = {med['snapshots'] / med['vtk']:.2f}; arrays equal: {same}; "
        f"largest position difference {worst:.3g}"
    )


if __name__ == "__main__":
    main()
