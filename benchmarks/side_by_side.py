"""benchmarks/run.py's figures for this checkout and another one, measured alternately.

    python benchmarks/side_by_side.py OTHER_CHECKOUT [--rounds 3] [--rows tube,hydro3d,scene]

On a shared machine two runs of run.py minutes apart differ by far more than a code change does;
here each figure is measured in its own process for each checkout in turn (this, other, this,
other, ...), ``--rounds`` times, and the best of each checkout's rounds is compared (the best is
the least disturbed by other load). Ratios are this checkout over the other (> 1: this one is
faster for rates, slower for wall times).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

ROWS = {
    "tube": [
        ("tube 1e+03 particle-updates/s", "tube_rate(1000, 20)"),
        ("tube 1e+04 particle-updates/s", "tube_rate(10_000, 20)"),
        ("tube 1e+05 particle-updates/s", "tube_rate(100_000, 20)"),
        ("tube 1e+05 particle-updates/s, 1 thread", "tube_rate(100_000, 20, threads=1)"),
    ],
    "hydro3d": [
        ("hydro3d 1e+03 particle-updates/s", "hydro3d_rate(1000, 10)"),
        ("hydro3d 1e+04 particle-updates/s", "hydro3d_rate(10_000, 10)"),
        ("hydro3d 1e+05 particle-updates/s", "hydro3d_rate(100_000, 10)"),
        ("hydro3d 1e+05 particle-updates/s, 1 thread", "hydro3d_rate(100_000, 10, threads=1)"),
    ],
    "scene": [
        ("scene sod.yaml wall s", "scene_time(SOD, {})"),
        ("scene sod_classic.yaml wall s", "scene_time(ROOT / 'scenes' / 'sod_classic.yaml', {})"),
        (
            "scene planet.yaml (150 particles, 2 t_dyn) wall s",
            "scene_time(ROOT / 'scenes' / 'planet.yaml', {'initial.bodies': [{'particles': 150}], 'time.t_end': "
            "3500.0, 'time.output_interval': 3500.0})",
        ),
    ],
}


def _measure(checkout: Path, expression: str) -> float:
    code = (
        f"import sys; sys.path.insert(0, {str(checkout / 'benchmarks')!r}); from run import *; "
        f"print(repr(float({expression})))"
    )
    env = dict(os.environ, PYTHONPATH=str(checkout), WARP_CACHE_PATH=str(checkout / ".warp_cache"))
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True, cwd=checkout
    )
    return float(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("other", type=Path, help="the other checkout (e.g. a git archive of the previous commit)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--rows", default="tube,hydro3d,scene", help="comma-separated groups: " + ", ".join(ROWS))
    args = ap.parse_args()
    print(f"| figure | this checkout (best of {args.rounds}) | {args.other} | ratio |")
    print("|---|---|---|---|")
    for group in args.rows.split(","):
        for name, expression in ROWS[group]:
            this, other = [], []
            for _ in range(args.rounds):
                this.append(_measure(ROOT, expression))
                other.append(_measure(args.other.resolve(), expression))
            wall = name.endswith("wall s")
            best_this, best_other = (min(this), min(other)) if wall else (max(this), max(other))
            print(f"| {name} | {best_this:.4g} | {best_other:.4g} | {best_this / best_other:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
