"""Linear and angular momentum of the collision, block by block, with individual time steps.

    python benchmarks/momentum_drift.py [--blocks 40] [--second-body 300] [--gravity-steps block|split|particle]
                                        [--hydro-kicks particle|pairwise]

Runs scenes/collision.yaml with ``integrator.timesteps: individual``, body 0 with 300 particles
and body 1 with ``--second-body`` particles, for ``--blocks`` blocks (every particle is
synchronised at a block's end) and prints every 5th block: the particles per time bin, the
largest component of the change of total momentum over sum |m v|, and of the change of angular
momentum over |L|. With two identical bodies (300 and 300: the same relaxed planet, translated)
linear momentum stays at round-off by the symmetry of the set-up; with different bodies (e.g.
350) it drifts as the angular momentum does: individual steps kick the two sides of a
cross-bin pair at different times (docs/timesteps.md, "What is conserved"), unless
``--hydro-kicks pairwise`` shares each pair's impulse (and ``--gravity-steps split``, which goes
with it, gives the block's gravity at its ends, where its torques cancel).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warpsph  # noqa: E402
from warpsph.run import Simulation  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", type=int, default=40)
    ap.add_argument("--second-body", type=int, default=300, help="particles of body 1 (body 0 has 300)")
    ap.add_argument(
        "--gravity-steps",
        choices=("block", "split", "particle"),
        default="block",
        help="integrator.gravity_steps (docs/timesteps.md)",
    )
    ap.add_argument(
        "--hydro-kicks",
        choices=("particle", "pairwise"),
        default="particle",
        help="integrator.hydro_kicks (docs/timesteps.md)",
    )
    args = ap.parse_args()
    scene = warpsph.load_scene(
        ROOT / "scenes" / "collision.yaml",
        {
            "integrator.timesteps": "individual",
            "integrator.gravity_steps": args.gravity_steps,
            "integrator.hydro_kicks": args.hydro_kicks,
            "initial.bodies": [{"particles": 300}, {"particles": args.second_body}],
            "time.t_end": 1e9,
            "output.vtk": False,
            "output.snapshots": False,
        },
    )
    sim = Simulation(scene)
    integ, st = sim.integrator, sim.state
    integ.start()

    def momenta():
        Y, m = st.Y.numpy(), st.mass.numpy()
        x, v = Y[:, :3], Y[:, 3:6]
        return (m[:, None] * v).sum(0), (m[:, None] * np.cross(x, v)).sum(0), np.abs(m[:, None] * v).sum()

    P0, L0, p_scale = momenta()
    print("| block | simulated s | particles per bin | max abs(dP) / sum abs(m v) | max abs(dL) / abs(L) |")
    print("|---|---|---|---|---|")
    t = 0.0
    for block in range(args.blocks):
        dt, _ = integ.step(integ.dt_next)
        t += dt
        if block % 5 == 0:
            P, L, _ = momenta()
            print(
                f"| {block} | {t * sim.units.time:.0f} | {np.bincount(integ.time_bin.numpy()).tolist()} "
                f"| {np.abs(P - P0).max() / p_scale:.2e} | {np.abs(L - L0).max() / np.abs(L0).max():.2e} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
