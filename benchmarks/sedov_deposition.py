"""How far the kernel-weighted energy deposition of scenes/sedov.yaml moves the blast's kinetic
energy away from the point explosion's, measured without SPH: the 1-D spherical Lagrangian solver
(warpsph/verify/exact/spherical_lagrangian.py) runs the same blast (E = 1, rho = 1, p = 1e-6,
gamma = 5/3, t = 0.05) with the specific energy of each shell proportional to the cubic spline
W(r, h0), h0 = eta x lattice spacing, as warpsph/initial/sedov_blast.py gives the particles.

    python benchmarks/sedov_deposition.py 16 46          # lattice particles per side
    python benchmarks/sedov_deposition.py 46 --shells 1600

Prints per lattice the 1-D kinetic and thermal energy at t = 0.05 beside the exact split
(exact/sedov.py) and a point deposition (the innermost 3 shells) on the same shells."""

from __future__ import annotations

import argparse

import numpy as np

from warpsph.initial.sedov_blast import cubic_spline_3d
from warpsph.verify.exact.sedov import SedovSolution
from warpsph.verify.exact.spherical_lagrangian import uniform_sphere
from warpsph.verify.spherical_errors import exact_kinetic_energy

GAMMA = 5.0 / 3.0
T_END = 0.05
AMBIENT_PRESSURE = 1.0e-6
ETA = 1.2  # scenes/sedov.yaml
OUTER_RADIUS = 0.6  # the blast reaches 0.347 by T_END


def blast(shells: int, specific_energy_shape: np.ndarray) -> dict:
    """Run the 1-D blast whose specific energy has the given shape per shell (sum dm e = 1)."""
    cold = uniform_sphere(shells, OUTER_RADIUS, density=1.0)
    energy = AMBIENT_PRESSURE / ((GAMMA - 1.0) * 1.0) + specific_energy_shape / np.sum(
        cold.shell_masses * specific_energy_shape
    )
    return uniform_sphere(shells, OUTER_RADIUS, density=1.0, energy=energy).run(T_END).energies()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("per_side", type=int, nargs="+", help="lattice particles per side of the unit box")
    parser.add_argument("--shells", type=int, default=800)
    args = parser.parse_args()
    kinetic_exact, _ = exact_kinetic_energy(SedovSolution(GAMMA, 1.0, 1.0), T_END)
    radii = np.linspace(0.0, OUTER_RADIUS, args.shells + 1)
    centres = (0.5 * (radii[1:] ** 3 + radii[:-1] ** 3)) ** (1.0 / 3.0)
    point = np.where(np.arange(args.shells) < 3, 1.0, 0.0)
    e = blast(args.shells, point)
    print(
        f"exact: E_kin {kinetic_exact:.4f}; point deposition on {args.shells} shells: "
        f"E_kin {e['kinetic']:.4f} ({e['kinetic'] / kinetic_exact - 1:+.1%})"
    )
    for n in args.per_side:
        h0 = ETA / n
        e = blast(args.shells, cubic_spline_3d(centres, h0))
        print(
            f"{n}^3 lattice (h0 = {h0:.4f}, deposition radius 2 h0 = {2 * h0:.3f}): "
            f"E_kin {e['kinetic']:.4f} ({e['kinetic'] / kinetic_exact - 1:+.1%}), E_th {e['thermal']:.4f}"
        )


if __name__ == "__main__":
    main()
