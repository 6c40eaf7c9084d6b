"""Convergence of the 1-D Evrard reference (warpsph/verify/exact/spherical_lagrangian.py) with the
number of shells: E_kin, E_th, E_pot at t = 0.8, 1.2, 3, the peaks of E_kin and E_th and the
minimum of E_pot, the total-energy drift, and for every quantity the difference to the next
coarser run and the observed order p = log(d_coarse / d_fine) / log(ratio) (counts in a fixed ratio, e.g.
doubling).

    python benchmarks/evrard_reference.py 500 1000 2000 4000 8000
    python benchmarks/evrard_reference.py 250 500 --set c_quadratic=2.0   # a solver option

The last run's values, extrapolated by Richardson with the last observed order, are printed
as the estimate of the converged reference."""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from warpsph.verify.exact.spherical_lagrangian import evrard_sphere

TIMES = (0.8, 1.2, 3.0)
RECORD_EVERY = 0.01  # the energy curve's sampling, for the peaks


def _extremum(times: np.ndarray, values: np.ndarray, sign: float) -> tuple[float, float]:
    """Time and value of the maximum of sign * values, refined by the parabola through the
    largest sample and its two neighbours."""
    k = int(np.argmax(sign * values))
    if 0 < k < len(values) - 1:
        y0, y1, y2 = values[k - 1 : k + 2]
        curvature = y0 - 2.0 * y1 + y2
        if curvature != 0.0:
            shift = 0.5 * (y0 - y2) / curvature
            return float(times[k] + shift * (times[1] - times[0])), float(y1 - 0.25 * (y0 - y2) * shift)
    return float(times[k]), float(values[k])


def measure(shells: int, options: dict) -> dict:
    start = time.process_time()
    sphere = evrard_sphere(shells, **options).run(TIMES[-1], record_every=RECORD_EVERY)
    history = sphere.history
    t = np.array([row["time"] for row in history])
    row = {"shells": shells, "steps": sphere.steps, "cpu_s": time.process_time() - start}
    for when in TIMES:
        k = int(np.argmin(np.abs(t - when)))
        for name in ("kinetic", "thermal", "potential"):
            row[f"{name}({when:g})"] = history[k][name]
    for name, sign in (("kinetic", 1.0), ("thermal", 1.0), ("potential", -1.0)):
        when, value = _extremum(t, np.array([r[name] for r in history]), sign)
        row[f"{name} {'min' if sign < 0 else 'max'}"] = value
        row[f"t({name} {'min' if sign < 0 else 'max'})"] = when
    totals = np.array([r["total"] for r in history])
    row["drift"] = float(np.max(np.abs(totals - totals[0])) / abs(history[0]["potential"]))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("shells", type=int, nargs="+")
    parser.add_argument(
        "--set", action="append", default=[], metavar="OPTION=VALUE", help="a SphericalLagrangian option (float)"
    )
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args()
    options = {key: float(value) for key, value in (item.split("=", 1) for item in args.set)}
    rows = []
    for shells in args.shells:
        rows.append(measure(shells, options))
        print(json.dumps(rows[-1]), flush=True)
    keys = [k for k in rows[0] if k not in ("shells", "steps", "cpu_s")]
    print("\n" + " | ".join(["quantity"] + [str(r["shells"]) for r in rows] + ["Richardson"]))
    for key in keys:
        values = [r[key] for r in rows]
        cells = [f"{v:.5f}" for v in values]
        extrapolated = ""
        if len(values) >= 3 and key != "drift":
            d_coarse, d_fine = values[-2] - values[-3], values[-1] - values[-2]
            if d_coarse * d_fine > 0.0 and abs(d_fine) < abs(d_coarse):
                ratio = rows[-1]["shells"] / rows[-2]["shells"]  # the same as the one before (doubling)
                order = math.log(d_coarse / d_fine) / math.log(ratio)
                extrapolated = f"{values[-1] + d_fine / (ratio**order - 1.0):.5f} (p = {order:.2f})"
        print(" | ".join([key] + cells + [extrapolated]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
