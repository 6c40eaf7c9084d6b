"""Reference runs of the shipped scenes, pinned by tests/test_reference.py.

Each case is a real run of a scene file through ``warpsph.run`` (relaxation included for the
planets: the relaxation cache is off, so the relaxation itself is pinned too). The stored
results, tests/data/reference_results.npz, were made by this file from the code before the hydro
restructure: first at commit ed2b14a, then again at a4c11e5, where relaxation began to stop on
its settling rule (it lands on every whole t_dyn, which changes the planets' steps); the
restructured code reproduces both bit for bit:

    PYTHONPATH=<checkout> python tests/reference_cases.py            # rewrite the reference
    PYTHONPATH=<checkout> python tests/reference_cases.py --check    # compare a checkout with it
    ... --long   also the full collision (80 000 s): total-energy change and merged r50

The fast cases (what the test runs) are sod.yaml and sod_best.yaml to their t_end, planet.yaml
with 400 particles to 4000 s, and the first steps of collision.yaml (to 330 s: 10 leapfrog steps).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
DATA = Path(__file__).with_name("data") / "reference_results.npz"
FIELDS = ("positions", "velocities", "internal_energy", "smoothing_length", "density", "pressure")

PLANET_BODY = {"source": "polytrope", "particles": 400, "mass": 1.7507e27, "radius": 7.0e7}
CASES = {
    "sod": ("sod.yaml", {}),
    "sod_best": ("sod_best.yaml", {}),
    "planet": ("planet.yaml", {"initial.bodies": [PLANET_BODY], "initial.relax.cache": False, "time.t_end": 4000.0}),
    "collision": ("collision.yaml", {"initial.relax.cache": False, "time.t_end": 330.0, "time.output_interval": 330.0}),
}
LONG = {"collision_full": ("collision.yaml", {"initial.relax.cache": False})}


def merged_r50(final: dict) -> float:
    """Radius about the common centre of mass that encloses half the mass of all particles."""
    m, x = final["masses"], final["positions"]
    r = np.linalg.norm(x - np.sum(m[:, None] * x, axis=0) / np.sum(m), axis=1)
    order = np.argsort(r)
    return float(r[order][np.searchsorted(np.cumsum(m[order]) / np.sum(m), 0.5)])


def relative_difference(value: np.ndarray, ref: np.ndarray) -> float:
    """max |value - ref| over a field, relative to the field's largest magnitude (a velocity that
    is zero in the reference makes an element-wise ratio meaningless)."""
    scale = float(np.max(np.abs(ref))) if ref.size else 0.0
    return float(np.max(np.abs(value - ref))) / scale if scale > 0 else float(np.max(np.abs(value - ref)))


def run_case(name: str) -> dict:
    """Run one case; return its final fields and step count (and, for a full run, its scalars)."""
    import warpsph

    file, overrides = {**CASES, **LONG}[name]
    result = warpsph.run(warpsph.load_scene(SCENES / file, overrides))
    out = {f"{name}/{k}": np.asarray(result.final[k]) for k in FIELDS}
    out[f"{name}/steps"] = np.asarray(result.summary["steps"])
    out[f"{name}/relative_energy_change"] = np.asarray(result.summary.get("relative_energy_change", np.nan))
    out[f"{name}/merged_r50"] = np.asarray(merged_r50(result.final))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare with the stored reference instead of writing it")
    ap.add_argument("--long", action="store_true", help="include the full collision run")
    args = ap.parse_args()
    names = list(CASES) + (list(LONG) if args.long else [])
    results = {}
    for name in names:
        results.update(run_case(name))
        print(name, "done", flush=True)
    if not args.check:
        if DATA.exists():
            results = {**dict(np.load(DATA)), **results}
        np.savez_compressed(DATA, **results)
        print(f"wrote {DATA}")
        return 0
    stored = dict(np.load(DATA))
    worst = 0.0
    for key, value in results.items():
        ref = stored[key]
        rel = relative_difference(value, ref)
        bitwise = np.array_equal(value, ref)
        worst = max(worst, rel)
        print(f"{key:40s} {'bitwise' if bitwise else f'max rel diff {rel:.3e}'}")
    return 0 if worst <= 1e-12 else 1


if __name__ == "__main__":
    sys.exit(main())
