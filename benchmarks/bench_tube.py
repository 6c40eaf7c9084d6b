"""Lab shock tube: warpsph against the report's dense-numpy + scipy RK45 approach, then scaling.

    python benchmarks/bench_tube.py                 # full table (baseline capped by --baseline-max)
    python benchmarks/bench_tube.py --quick         # N = 400 and 1600 only, scaling to 1e5

Part 1 runs both codes side by side in one process on the lab tube (t = 0.2, h = 0.01 * 400/N,
L1 on |x| < 0.4 against the exact solution). warpsph runs twice: with the report's settings
(scenes/sod.yaml, RK45) and with leapfrog at Courant 0.6 (a setting of equal or lower L1).
The dense baseline is run only up to --baseline-max particles; above, its time is estimated
from timed right-hand-side calls times its evaluation count scaled from the smaller runs
(marked "est.").

Part 2 runs warpsph alone from 1e3 to 1e6 particles for a fixed number of leapfrog steps and
prints the cost per particle-step, which is flat for an O(N) method.
Times are wall-clock seconds on this machine; the first warpsph run of each configuration is a
warm-up (kernel compilation) and is not counted.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warpsph  # noqa: E402
from benchmarks import baseline_numpy  # noqa: E402
from warpsph.verify.exact.riemann import GasState, RiemannSolution, l1_errors  # noqa: E402

SCENE = ROOT / "scenes" / "sod.yaml"
LAB = RiemannSolution(GasState(1.0, 0.0, 1.0), GasState(0.25, 0.0, 0.1795), 1.4)

SETTINGS = {
    "warpsph rk45 (report)": {},
    "warpsph leapfrog C=0.6": {"integrator.method": "leapfrog", "integrator.courant": 0.6},
}


def run_warpsph(n: int, extra: dict, repeats: int = 1) -> dict:
    overrides = {"initial.particles": n, "hydro.smoothing.length": 0.01 * 400 / n, **extra}
    scene = warpsph.load_scene(SCENE, overrides)
    best = None
    for _ in range(repeats):
        result = warpsph.run(scene)
        s = result.summary
        if best is None or s["wall_time_s"]["total"] < best["wall_time_s"]["total"]:
            best = s
    return best


def run_baseline(n: int) -> dict:
    out = baseline_numpy.simulate(n)
    err = l1_errors(out["x"], out["rho"], out["v"], out["p"], out["e"], LAB, 0.2)
    return {"wall": out["wall_s"], "nfev": out["nfev"], "l1": err["density"]}


def part1(sizes, baseline_max: int) -> None:
    print("## Lab tube, t = 0.2: warpsph vs dense numpy + scipy RK45 (same equations)\n")
    print("| N | code | wall s | steps / RHS evals | L1(rho) | baseline / warpsph |")
    print("|---|---|---|---|---|---|")
    nfev_seen = {}
    for n in sizes:
        if n <= baseline_max:
            base = run_baseline(n)
            nfev_seen[n] = base["nfev"]
            base_note = ""
        else:
            per_call = baseline_numpy.time_rhs(n, calls=2)
            # RHS evaluations grow ~N^0.86 from the measured runs (164 at 400, 548 at 1600)
            known = sorted(nfev_seen)
            if len(known) >= 2:
                a, b = known[-2], known[-1]
                slope = np.log(nfev_seen[b] / nfev_seen[a]) / np.log(b / a)
                nfev = nfev_seen[b] * (n / b) ** slope
            else:
                nfev = 164 * (n / 400) ** 0.87
            base = {"wall": per_call * nfev, "nfev": int(nfev), "l1": float("nan")}
            base_note = " est."
        print(
            f"| {n} | dense numpy + scipy RK45{base_note} | {base['wall']:.3g} | {base['nfev']} evals "
            f"| {base['l1']:.4g} | 1 |"
        )
        for label, extra in SETTINGS.items():
            run_warpsph(n, extra)  # warm-up: compiles/loads kernels
            s = run_warpsph(n, extra, repeats=3 if n <= 1600 else 1)
            wall = s["wall_time_s"]["total"]
            print(
                f"| {n} | {label} | {wall:.3g} (stepping {s['wall_time_s']['stepping']:.3g}) | {s['steps']} "
                f"/ {s['rhs_evaluations']} | {s['l1_errors']['density']:.4g} | {base['wall'] / wall:.1f}x |"
            )
        sys.stdout.flush()


def part2(sizes, steps: int) -> None:
    print(f"\n## warpsph alone: {steps} leapfrog steps (Courant 0.3) of the lab tube, h = 0.01 * 400/N\n")
    print("| N | stepping s | particle-steps/s | cost per particle-step (ns) |")
    print("|---|---|---|---|")
    for n in sizes:
        extra = {
            "integrator.method": "leapfrog",
            "integrator.max_steps": steps + 1,
            "time.t_end": 1.0,
            "time.output_interval": 1.0,
        }
        scene = warpsph.load_scene(SCENE, {"initial.particles": n, "hydro.smoothing.length": 0.01 * 400 / n, **extra})
        sim = warpsph.Simulation(scene)
        integ = sim.integrator
        integ.start()
        integ.step(integ.dt_next)  # compile/load, then capture
        integ.step(integ.dt_next)
        t0 = time.perf_counter()
        for _ in range(steps):
            integ.step(integ.dt_next)
        elapsed = time.perf_counter() - t0
        print(f"| {n} | {elapsed:.3g} | {n * steps / elapsed:.3g} | {elapsed / (n * steps) * 1e9:.0f} |")
        sys.stdout.flush()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="N = 400, 1600; scaling up to 1e5")
    ap.add_argument("--baseline-max", type=int, default=1600, help="largest N the dense baseline really runs")
    ap.add_argument("--steps", type=int, default=20, help="steps per size in part 2")
    args = ap.parse_args()
    part1([400, 1600] if args.quick else [400, 1600, 6400], args.baseline_max)
    part2([1000, 10_000, 100_000] if args.quick else [1000, 10_000, 100_000, 1_000_000], args.steps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
