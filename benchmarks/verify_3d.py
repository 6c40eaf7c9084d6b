"""Re-score finished 3-D verification runs from their output folders (summary.json's figures
recomputed from the last snapshot with the current verification code), and print them.

    python benchmarks/verify_3d.py out/sedov97k [out/...]
"""

from __future__ import annotations

import json
import sys

import warpsph
from warpsph.scene import Scene, resolve


def main(folders: list[str]) -> None:
    import yaml

    for folder in folders:
        results = warpsph.load_results(folder)
        scene = Scene(resolve(yaml.safe_load(open(f"{folder}/scene.yaml"))))
        exact = scene["verification"]["exact"]
        t = results["summary"]["t_end"]
        if exact == "sedov":
            from warpsph.verification_spherical import sedov_errors

            figures = sedov_errors(scene, results["final"], t)
        elif exact == "spherical_collapse":
            from warpsph.verification_spherical import collapse_energies

            figures = collapse_energies(scene, results["diagnostics"])
        else:
            from warpsph.verification import riemann_errors

            figures = riemann_errors(scene, results["final"], t)
        print(folder, json.dumps(figures, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
