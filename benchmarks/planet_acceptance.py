"""Acceptance figures of a planet or collision run, from its diagnostics.csv (not a test).

    python benchmarks/planet_acceptance.py OUT [OUT ...]

For each run folder: the largest change over the run of r50 and r90 per body (relative to the
first output), of the total energy relative to |E_grav| at the start, and of the total linear and
angular momentum relative to M v_esc and M R v_esc (M the total mass, R the radius of body 0 from
the scene, v_esc = sqrt(2 G M / R)); whether every diagnostic stayed finite.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
import yaml


def figures(out: Path) -> dict:
    rows = list(csv.DictReader(open(out / "diagnostics.csv", newline="")))
    cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    scene = yaml.safe_load((out / "scene.yaml").read_text())
    G = scene["gravity"]["G"]
    body0 = scene["initial"]["bodies"][0]
    R = float(body0["radius"]) if body0["source"] == "polytrope" else float(cols["r90_body0"][0])
    snap = sorted((out / "snapshots").glob("*.hdf5"))
    import h5py

    with h5py.File(snap[0], "r") as f:
        M = float(np.sum(f["PartType0/Masses"][...]))
    v_esc = math.sqrt(2.0 * G * M / R)
    E = cols["total_energy"]
    Eg0 = abs(cols["gravitational_energy"][0])
    P = np.stack([cols[f"momentum_{c}"] for c in "xyz"], axis=1)
    L = np.stack([cols[f"angular_momentum_{c}"] for c in "xyz"], axis=1)
    out_fig = {
        "outputs": len(rows),
        "t_end_s": float(cols["time"][-1]),
        "finite": bool(all(np.all(np.isfinite(v)) for v in cols.values())),
        "dE/|Eg|": float(np.max(np.abs(E - E[0])) / Eg0),
        "dE/|Eg| end": float((E[-1] - E[0]) / Eg0),
        "dP/(M v_esc)": float(np.max(np.linalg.norm(P - P[0], axis=1)) / (M * v_esc)),
        "dL/(M R v_esc)": float(np.max(np.linalg.norm(L - L[0], axis=1)) / (M * R * v_esc)),
    }
    for key in sorted(k for k in cols if k.startswith(("r50_", "r90_", "central_density_"))):
        x = cols[key]
        out_fig[f"max|{key}/t0 - 1|"] = float(np.max(np.abs(x / x[0] - 1.0)))
    bodies = _body_track(snap, G)
    if bodies is not None:
        out_fig.update(bodies)
    summary = out / "summary.json"
    if summary.is_file():
        import json

        s = json.loads(summary.read_text())
        out_fig["steps"] = s.get("steps")
        out_fig["wall_s"] = s.get("wall_time_s", {}).get("total")
    return out_fig


def _body_track(snapshots, G) -> dict | None:
    """Two bodies: distance of their centres of mass over time, first contact (centre distance
    below the sum of their initial r90), the point-mass orbital energy at the end and the end state."""
    import h5py

    rows = []
    for path in snapshots:
        with h5py.File(path, "r") as f:
            part = f["PartType0"]
            if "BodyIDs" not in part:
                return None
            b = part["BodyIDs"][...]
            if len(np.unique(b)) != 2:
                return None
            x, v, m = part["Coordinates"][...], part["Velocities"][...], part["Masses"][...]
            t = float(np.ravel(f["Header"].attrs["Time"])[0])  # SWIFT: a 1-element array
        c, w, M = [], [], []
        for k in (0, 1):
            s = b == k
            M.append(np.sum(m[s]))
            c.append(np.sum(m[s, None] * x[s], axis=0) / M[-1])
            w.append(np.sum(m[s, None] * v[s], axis=0) / M[-1])
        r = [np.sort(np.linalg.norm(x[b == k] - c[k], axis=1)) for k in (0, 1)]
        rows.append((t, np.linalg.norm(c[1] - c[0]), np.linalg.norm(w[1] - w[0]), M, r))
    t0, d0, _, M, r = rows[0]
    r90 = [rr[int(0.9 * len(rr))] for rr in r]
    contact = next((t for t, d, *_ in rows if d < r90[0] + r90[1]), None)
    t, d, v, M, _ = rows[-1]
    mu = M[0] * M[1] / (M[0] + M[1])
    e_orb = 0.5 * mu * v * v - G * M[0] * M[1] / d
    dmin = min(row[1] for row in rows)
    return {
        "centre distance start m": float(d0),
        "centre distance min m": float(dmin),
        "centre distance end m": float(d),
        "first contact s": float(contact) if contact is not None else float("nan"),
        "orbital energy end J": float(e_orb),
        "end state": _end_state(e_orb, G * M[0] * M[1], r90),
    }


def _end_state(e_orb, gmm, r90) -> str:
    """merged: bound, and the point-mass orbit's semi-major axis a = G M0 M1 / (2 |E|) fits inside
    the bodies (2 a < r90_0 + r90_1: the cores orbit inside a common envelope); bound, separated:
    they will meet again; re-separating: unbound."""
    if e_orb >= 0:
        return "re-separating (unbound)"
    a = gmm / (2.0 * -e_orb)
    return f"merged (a = {a:.3g} m)" if 2.0 * a < r90[0] + r90[1] else f"bound, separated (a = {a:.3g} m)"


def main(argv) -> int:
    for arg in argv:
        print(f"== {arg}")
        for k, v in figures(Path(arg)).items():
            print(f"  {k:32s} {v:.3e}" if isinstance(v, float) else f"  {k:32s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
