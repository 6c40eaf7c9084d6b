"""Individual against global time steps on the same collision, side by side in one process.

    python benchmarks/bench_timesteps.py [--particles 3000] [--t-end 3000] [--time-bins 12] [--courant C] [--keep DIR]
                                         [--modes ...]
    python benchmarks/bench_timesteps.py --bins [--particles 3000]
    python benchmarks/bench_timesteps.py --sedov [--particles 8000]

Runs scenes/collision.yaml with ``--particles`` per body (relaxed once, cached) to ``--t-end``
seconds (3000 s: first contact of the shipped impact) once per ``--modes`` entry (default:
``integrator.timesteps: global`` then ``individual``; ``individual-particle-gravity`` is
individual steps with ``integrator.gravity_steps: particle``, ``individual-gravity-factor-0.5`` and ``-1.0``
with ``integrator.gravity_factor`` 0.5 and 1.0, ``individual-pairwise`` with ``integrator.hydro_kicks: pairwise``,
``individual-pairwise-split`` with that and ``integrator.gravity_steps: split``), without frames, movie or stills, and
prints for each: blocks (time-loop steps), substeps, force evaluations per particle per unit simulated time, the energy
error |dE|/|E_grav|, and the stepping and whole-run wall times; then the global / individual ratios.
The relaxation runs before both (its cache is shared), so the runs differ only in their steps.

``--bins`` instead prints, for one relaxed body, the quantiles of the particles' step limits at
t = 0 and how many particles each bin holds after the first block: the gain individual steps
can give before any shock.

``--sedov`` runs scenes/sedov.yaml (viscosity switch off) with ``--particles`` particles three
times: global steps, individual with the limiter, individual without it; for each the force
evaluations per particle, the energy error, the shock radius and kinetic energy against the
exact solution, and the stepping time.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warpsph  # noqa: E402
from warpsph.results import load_results  # noqa: E402

#: angular momentum unit: one lab planet's mass, radius and surface escape speed sqrt(2 G M / R)
L_UNIT = 1.7507e27 * 7.0e7 * 5.78e4  # kg m^2 / s


#: --modes: name -> (integrator.timesteps, integrator.gravity_steps)
MODES = {
    "global": ("global", None),
    "individual": ("individual", "block"),
    "individual-particle-gravity": ("individual", "particle"),
    "individual-gravity-factor-0.5": ("individual", "block"),
    "individual-gravity-factor-1.0": ("individual", "block"),
    "individual-pairwise": ("individual", "block"),
    "individual-pairwise-split": ("individual", "split"),
}


def scene(particles: int, t_end: float, mode: str, bins: int, courant: float | None = None):
    body = {"particles": particles}
    name, (mode, gravity_steps) = mode, MODES[mode]
    extra = {} if gravity_steps is None else {"integrator.gravity_steps": gravity_steps}
    if name.startswith("individual-pairwise"):
        extra["integrator.hydro_kicks"] = "pairwise"
    if name.startswith("individual-gravity-factor-"):
        extra["integrator.gravity_factor"] = float(name.rsplit("-", 1)[1])
    # the scene's Courant and force factors (0.3, 0.25), or both scaled by courant / 0.3
    factors = (
        {}
        if courant is None
        else {
            "integrator.courant": courant,
            "integrator.force_factor": courant * 0.25 / 0.3,
            "integrator.gravity_factor": courant * 0.25 / 0.3,
        }
    )
    return warpsph.load_scene(
        ROOT / "scenes" / "collision.yaml",
        {
            "initial.bodies": [body, body],
            "time.t_end": t_end,
            "time.output_interval": t_end / 2,
            "output.vtk": False,
            "render.movie": False,
            "render.stills": False,
            "integrator.timesteps": mode,
            "integrator.time_bins": bins,
            **factors,
            **extra,
        },
    )


def bin_occupancy(particles: int, bins: int) -> None:
    import numpy as np

    from warpsph.run import Simulation

    sim = Simulation(
        warpsph.load_scene(
            ROOT / "scenes" / "planet.yaml",
            {
                "initial.bodies": [{"particles": particles}],
                "integrator.timesteps": "individual",
                "integrator.time_bins": bins,
            },
        )
    )
    integ = sim.integrator
    integ.start()
    limits = sim.state.dt_limit.numpy()
    q = np.quantile(limits, [0.0, 0.01, 0.1, 0.5, 0.9, 1.0])
    print(f"step limits (internal time), min / 1% / 10% / 50% / 90% / max: {' / '.join(f'{v:.3g}' for v in q)}")
    block = integ.dt_next
    integ.step(block)
    print(
        f"block {block:.3g} = {block / limits.min():.0f} x the smallest limit; particles per bin 0, 1, "
        f"...: {np.bincount(integ.time_bin.numpy()).tolist()}"
    )
    print(
        f"force evaluations per particle in the block: individual {integ.particle_evaluations / particles - 1:.2f}, "
        f"global {block / limits.min():.0f}"
    )


def sedov(particles: int, bins: int) -> None:
    print(f"Sedov blast, {particles} particles, viscosity switch off, time_bins {bins}")
    print(
        "| timesteps | limiter | force evaluations / particle | abs(dE)/E | shock radius error | E_kin / exact | "
        "stepping s |"
    )
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for mode, limiter in (("global", True), ("individual", True), ("individual", False)):
            sc = warpsph.load_scene(
                ROOT / "scenes" / "sedov.yaml",
                {
                    "initial.particles": particles,
                    "hydro.viscosity.switch": "none",
                    "integrator.timesteps": mode,
                    "integrator.time_bins": bins,
                    "integrator.limiter": limiter,
                },
            )
            out = Path(tmp) / f"{mode}_{limiter}"
            warpsph.run(sc, out_dir=out)
            s = load_results(out)["summary"]
            sd = s["sedov"]
            evals = s.get("force_evaluations_per_particle", s["rhs_evaluations"])
            print(
                f"| {mode} | {'–' if mode == 'global' else 'on' if limiter else 'off'} | {evals:.3g} "
                f"| {abs(s['relative_energy_change']):.2e} | {sd['shock_radius_relative_error']:+.2%} "
                f"| {sd['kinetic_energy'] / sd['kinetic_energy_exact']:.3f} | {s['wall_time_s']['stepping']:.1f} |",
                flush=True,
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=3000, help="particles per body")
    ap.add_argument("--t-end", type=float, default=3000.0, help="simulated seconds (3000: first contact)")
    ap.add_argument("--time-bins", type=int, default=12)
    ap.add_argument(
        "--courant",
        type=float,
        default=None,
        help="Courant factor, the force factor scaled with it (default: the scene's 0.3 and 0.25)",
    )
    ap.add_argument(
        "--keep",
        type=Path,
        default=None,
        help="keep both runs' output folders under this folder (global/, individual/)",
    )
    ap.add_argument(
        "--sedov", action="store_true", help="the Sedov blast: global, individual with and without the limiter"
    )
    ap.add_argument("--bins", action="store_true", help="step limits and bin occupancy of one body after one block")
    ap.add_argument(
        "--modes",
        nargs="+",
        choices=tuple(MODES),
        default=["global", "individual"],
        help="runs to make (individual: gravity once per block; individual-particle-gravity: "
        "gravity for the active particles at every substep)",
    )
    args = ap.parse_args()
    if args.bins:
        bin_occupancy(args.particles, args.time_bins)
        return
    if args.sedov:
        sedov(args.particles, args.time_bins)
        return
    from warpsph.initial.planets import planets_setup

    planets_setup(
        scene(args.particles, args.t_end, "global", args.time_bins, args.courant)
    )  # relaxed (or read) once, before either run
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        base = args.keep if args.keep is not None else Path(tmp)
        for mode in args.modes:
            wall = time.perf_counter()
            warpsph.run(scene(args.particles, args.t_end, mode, args.time_bins, args.courant), out_dir=base / mode)
            wall = time.perf_counter() - wall
            res = load_results(base / mode)
            s, d = res["summary"], res["diagnostics"]
            per_particle = s.get("force_evaluations_per_particle", s["rhs_evaluations"])
            E = np.array([r["total_energy"] for r in d])
            L = np.array([[r[f"angular_momentum_{a}"] for a in "xyz"] for r in d])
            rows[mode] = dict(
                blocks=s["steps"],
                substeps=s.get("substeps", s["steps"]),
                evals=per_particle / args.t_end,
                # the largest errors at any output (through the impact, not only at the end)
                dE=float(np.max(np.abs(E - E[0]))) / abs(d[0]["gravitational_energy"]),
                dL=float(np.max(np.linalg.norm(L - L[0], axis=1))) / L_UNIT,
                stepping=s["wall_time_s"]["stepping"],
                total=wall,
            )
            rows[mode]["gravity_evals"] = s.get("gravity_evaluations_per_particle", per_particle) / args.t_end
            print(f"{mode}: {rows[mode]}", flush=True)
    print(f"\n2 x {args.particles} collision to t = {args.t_end:g} s, time_bins {args.time_bins}")
    print(
        "| timesteps | steps (blocks) | substeps | force evaluations / particle / s | gravity evaluations / "
        "particle / s | max abs(dE)/abs(E_grav) | max abs(dL) / (M R v_esc) | stepping s | run s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for mode, r in rows.items():
        print(
            f"| {mode} | {r['blocks']} | {r['substeps']} | {r['evals']:.4g} | {r['gravity_evals']:.4g} "
            f"| {r['dE']:.2e} | {r['dL']:.2e} | {r['stepping']:.1f} | {r['total']:.1f} |"
        )
    if "global" in rows:
        g = rows["global"]
        for mode, i in rows.items():
            if mode != "global":
                print(
                    f"\nglobal / {mode}: force evaluations {g['evals'] / i['evals']:.2f}x, "
                    f"stepping {g['stepping'] / i['stepping']:.2f}x, end to end {g['total'] / i['total']:.2f}x"
                )


if __name__ == "__main__":
    main()
