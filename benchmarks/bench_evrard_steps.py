"""Individual against global time steps on the Evrard collapse, side by side in one process.

    python benchmarks/bench_evrard_steps.py [--particles 10000] [--t-end 1.2] [--rounds 1]
                                            [--mode NAME=KEY:VALUE,KEY:VALUE ...]

Runs scenes/evrard.yaml (``--particles`` asked for; the stretched lattice keeps 9328 of 10000)
to ``--t-end`` with outputs every 0.1, once per mode (default: ``global`` and ``individual``,
that is ``integrator.timesteps`` global and individual with the scene's other settings; each
``--mode`` adds a named run with extra scene keys, e.g. ``--mode gf1=integrator.timesteps:individual,
integrator.gravity_factor:1.0``). With ``--rounds R`` the modes run R times in turn (A B A B ...)
and the best wall time of each is kept. No timed run compiles: a short untimed run of each mode
loads its modules first.

Prints for each mode: blocks (time-loop steps), substeps, force evaluations (particle updates)
per particle, stepping wall time, E_kin, E_th and E_pot at t = 0.8 and 1.2 relative to the
first mode's, and the largest total-energy error |E(t) - E(0)| / |E_pot(0)| over the outputs
(the issue's targets: energies within 1 % of the global run's, total energy within 1e-3);
then the first mode's stepping time over each mode's.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warpsph  # noqa: E402
from warpsph.results import load_results  # noqa: E402

DEFAULT_MODES = {"global": {"integrator.timesteps": "global"}, "individual": {"integrator.timesteps": "individual"}}
CHECK_TIMES = (0.8, 1.2)


def parse_mode(text: str) -> tuple[str, dict]:
    name, _, keys = text.partition("=")
    extra = {}
    for item in filter(None, keys.split(",")):
        key, _, value = item.partition(":")
        extra[key] = yaml.safe_load(value)
    return name, extra


def scene(particles: int, t_end: float, extra: dict, output_interval: float = 0.1):
    return warpsph.load_scene(
        ROOT / "scenes" / "evrard.yaml",
        {
            "initial.particles": particles,
            "time.t_end": t_end,
            "time.output_interval": output_interval,
            "output.vtk": False,
            **extra,
        },
    )


def energies_at(diagnostics: list[dict], t: float) -> dict | None:
    for row in diagnostics:
        if abs(row["time"] - t) < 1e-9:
            return row
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=10000)
    ap.add_argument("--t-end", type=float, default=1.2)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--mode", action="append", default=[], help="NAME=KEY:VALUE,... (repeatable)")
    ap.add_argument("--only-extra", action="store_true", help="run the --mode entries only, not the two defaults")
    args = ap.parse_args()
    modes = {} if args.only_extra else dict(DEFAULT_MODES)
    modes.update(parse_mode(m) for m in args.mode)

    rows: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, extra in modes.items():  # load every module once, untimed
            warpsph.run(scene(args.particles, 1e-3, extra, 1e-3), out_dir=Path(tmp) / f"warm-{name}")
        for r in range(args.rounds):
            for name, extra in modes.items():
                out = Path(tmp) / f"{name}-{r}"
                warpsph.run(scene(args.particles, args.t_end, extra), out_dir=out)
                res = load_results(out)
                s, d = res["summary"], res["diagnostics"]
                stepping = s["wall_time_s"]["stepping"]
                if name in rows and rows[name]["stepping"] <= stepping:
                    continue
                E = np.array([row["total_energy"] for row in d])
                row = dict(
                    blocks=s["steps"],
                    substeps=s.get("substeps", s["steps"]),
                    updates=s.get("force_evaluations_per_particle", s["rhs_evaluations"]),
                    stepping=stepping,
                    dE=float(np.max(np.abs(E - E[0]))) / abs(d[0]["gravitational_energy"]),
                    at={t: energies_at(d, t) for t in CHECK_TIMES},
                )
                rows[name] = row
                print(f"round {r} {name}: {stepping:.1f} s stepping, {row['blocks']} blocks", flush=True)

    first = next(iter(rows))
    ref = rows[first]
    print(f"\nEvrard collapse, {args.particles} particles asked for, to t = {args.t_end:g}, best of {args.rounds}")
    head = "| mode | blocks | substeps | updates / particle | stepping s | "
    head += " | ".join(f"E_kin, E_th, E_pot at {t:g} vs {first}" for t in CHECK_TIMES)
    print(head + " | max abs(E - E0) / abs(E_pot(0)) | speed-up vs " + first + " |")
    print("|---" * (7 + len(CHECK_TIMES)) + "|")
    for name, r in rows.items():
        cells = []
        for t in CHECK_TIMES:
            a, b = r["at"][t], ref["at"][t]
            if a is None or b is None:
                cells.append("–")
                continue
            rel = [a[k] / b[k] - 1.0 for k in ("kinetic_energy", "thermal_energy", "gravitational_energy")]
            cells.append(", ".join(f"{x:+.2%}" for x in rel))
        print(
            f"| {name} | {r['blocks']} | {r['substeps']} | {r['updates']:.1f} | {r['stepping']:.1f} | "
            + " | ".join(cells)
            + f" | {r['dE']:.2e} | {ref['stepping'] / r['stepping']:.2f}x |"
        )


if __name__ == "__main__":
    main()
