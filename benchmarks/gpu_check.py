"""The same scenes on cuda:0 and on the CPU: agreement and speed.

    python benchmarks/gpu_check.py                  # lab tube, classic Sod, small planet scenes
    python benchmarks/gpu_check.py scenes/sod.yaml --set initial.particles=100000

For each scene: final density, positions and velocities on both devices (max relative
difference, which round-off and the order of floating-point operations inside a kernel keep at
~1e-12 in float64 for short runs), L1 errors where an exact solution exists, and the stepping
time on each device with their ratio. Without a CUDA device it says so and exits 0.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warp as wp  # noqa: E402

import warpsph  # noqa: E402
from warpsph.config.scene import parse_override  # noqa: E402

DEFAULT_SCENES = [
    ("scenes/sod.yaml", {}),
    ("scenes/sod_classic.yaml", {}),
    (
        "scenes/sod.yaml",
        {
            "initial.particles": 100_000,
            "hydro.smoothing.length": 0.01 * 400 / 100_000,
            "time.t_end": 0.01,
            "time.output_interval": 0.01,
        },
    ),
    ("scenes/planet.yaml", {}),
    ("scenes/collision.yaml", {}),
]


def max_rel(a, b):
    scale = np.maximum(np.abs(a).max(), 1e-300)
    return float(np.abs(a - b).max() / scale)


def compare(path, overrides):
    scene = warpsph.load_scene(ROOT / path, {k: v for k, v in overrides.items() if v is not None})
    results = {}
    for device in ("cpu", "cuda:0"):
        warpsph.run(scene, device=device)  # warm-up: compile and load the kernels on this device
        results[device] = warpsph.run(scene, device=device)
    a, b = results["cpu"], results["cuda:0"]
    row = {
        "scene": f"{path} {overrides or ''}".strip(),
        "particles": a.summary["particles"],
        "steps cpu/cuda": f"{a.summary['steps']}/{b.summary['steps']}",
        "density": max_rel(a.final["density"], b.final["density"]),
        "positions": max_rel(a.final["positions"], b.final["positions"]),
        "velocities": max_rel(a.final["velocities"], b.final["velocities"]),
        "cpu stepping s": a.summary["wall_time_s"]["stepping"],
        "cuda stepping s": b.summary["wall_time_s"]["stepping"],
    }
    row["speed-up"] = row["cpu stepping s"] / max(row["cuda stepping s"], 1e-12)
    if "l1_errors" in a.summary:
        row["L1 rho cpu/cuda"] = f"{a.summary['l1_errors']['density']:.5g}/{b.summary['l1_errors']['density']:.5g}"
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?", help="one scene instead of the default list")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    if not any(d.is_cuda for d in wp.get_devices()):
        print(
            "gpu_check: no CUDA device on this machine (Warp sees: "
            + ", ".join(d.alias for d in wp.get_devices())
            + "); nothing to compare"
        )
        return 0
    todo = (
        [(args.scene, dict(parse_override(s) for s in args.overrides))]
        if args.scene
        else [(p, o) for p, o in DEFAULT_SCENES if (ROOT / p).exists()]
    )
    rows = []
    for path, overrides in todo:
        try:
            rows.append(compare(path, overrides))
        except warpsph.SceneError as exc:
            print(f"gpu_check: {path}: {exc}")
    if rows:
        keys = list(rows[0])
        print("| " + " | ".join(keys) + " |")
        print("|" + "---|" * len(keys))
        for r in rows:
            print(
                "| "
                + " | ".join(f"{r.get(k, ''):.3g}" if isinstance(r.get(k), float) else str(r.get(k, "")) for k in keys)
                + " |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
