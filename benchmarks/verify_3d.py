"""Re-score finished 3-D verification runs from their output folders (summary.json's figures
recomputed from the last snapshot with the current verification code), and print them.

    python benchmarks/verify_3d.py out/sedov97k [out/...]
    python benchmarks/verify_3d.py --shells 8000 out/evrard10k    # Evrard against a finer 1-D reference
"""

from __future__ import annotations

import argparse
import json

import warpsph
from warpsph.config.params import Params
from warpsph.config.scene import Scene, resolve
from warpsph.verify.registry import verification_of


def main(folders: list[str], shells: int | None) -> None:
    import yaml

    for folder in folders:
        results = warpsph.load_results(folder)
        data = yaml.safe_load(open(f"{folder}/scene.yaml"))
        if shells is not None and data.get("verification", {}).get("exact") == "spherical_collapse":
            data["verification"]["shells"] = shells
        params = Params.from_scene(Scene(resolve(data)))
        check = verification_of(params)
        figures = check.score(params, results["final"], results["summary"]["t_end"], results["diagnostics"])
        print(folder, json.dumps(figures, indent=1))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", help="output folders of finished runs")
    parser.add_argument(
        "--shells", type=int, help="Evrard: shells of the 1-D reference (default: the run's verification.shells)"
    )
    args = parser.parse_args()
    main(args.folders, args.shells)
