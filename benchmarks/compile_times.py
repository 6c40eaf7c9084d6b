"""Kernel compilation per scene: how many Warp modules a scene loads, how long the first run
compiles them and how long a later run loads them from the kernel cache.

    python benchmarks/compile_times.py [SCENE.yaml ...]     (default: the scenes below)

Each scene is set up and stepped once in a fresh process with an empty Warp kernel cache
(first run: every module compiles), then again with that cache (cached: every module loads).
Figures are the sums of Warp's own module-load times ("Module ... took N ms (compiled|cached)");
"generated" counts the modules of the pair kernels generated for the scene's scheme
(kernels/pairs: one module per kernel). Planet scenes use the relaxed planet of the normal cache
(the relaxation is not part of the figure); the kernel cache is the only thing emptied.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENES = ["sod.yaml", "sod_best.yaml", "sod_classic.yaml", "planet.yaml", "collision.yaml"]
GENERATED = ("pair_pass__",)  # the pair passes (kernels/pairs/pass_kernel.py names each module pair_pass__<pass>)
LOAD = re.compile(r"Module (\S+) \S+ load on device '[^']+' took ([0-9.]+) ms\s+\((compiled|cached)\)")

STEP_ONCE = """
import sys
import warpsph
scene = warpsph.load_scene(sys.argv[1])
sim = warpsph.Simulation(scene)
sim.integrator.start()
sim.integrator.step(sim.integrator.dt_next)
import warp
warp.synchronize()
"""


def _loads(scene: Path, cache: str) -> list[tuple[str, float, str]]:
    env = dict(os.environ, WARP_CACHE_PATH=cache, PYTHONPATH=str(ROOT), WARPSPH_VERBOSE_WARP="1")
    out = subprocess.run(
        [sys.executable, "-c", STEP_ONCE, str(scene)], env=env, capture_output=True, text=True, check=True
    )
    return [(m.group(1), float(m.group(2)) / 1000.0, m.group(3)) for m in LOAD.finditer(out.stdout + out.stderr)]


def main(argv: list[str]) -> int:
    scenes = [Path(a) for a in argv] or [ROOT / "scenes" / s for s in SCENES]
    print("| scene | modules | generated | first run: compile s | later run: load s |")
    print("|---|---|---|---|---|")
    for scene in scenes:
        with tempfile.TemporaryDirectory() as cache:
            first = _loads(scene, cache)
            again = _loads(scene, cache)
        generated = sum(1 for name, _, _ in first if name.startswith(GENERATED))
        compiled = sum(t for _, t, how in first if how == "compiled")
        cached = sum(t for _, t, how in again if how == "cached")
        recompiled = sum(1 for _, _, how in again if how == "compiled")
        note = f" ({recompiled} compiled again!)" if recompiled else ""
        print(f"| {scene.name} | {len(first)} | {generated} | {compiled:.1f} | {cached:.3f}{note} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
