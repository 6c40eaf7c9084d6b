"""Size and CPU time of the map files (OUT/maps/map_NNNNN.hdf5) at gzip levels 1..4 (not a test).

Rewrites the maps of an output folder (default out/collision, made by ``python -m warpsph
scenes/collision.yaml``) into a temporary folder, every float32 layer with the shuffle filter
and gzip at each level, the levels alternated over --repeat rounds (side by side in this run);
prints per level the median CPU seconds a file (process time: the machine may be shared), the
total size, and checks that every file reads back bit for bit.

    python benchmarks/bench_map_compression.py [--out out/collision] [--files 40] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

LEVELS = (1, 2, 3, 4)


def layers(path: Path) -> dict:
    """name -> float32 array of every compressed dataset of a map file (root and panels)."""
    out = {}
    with h5py.File(path) as f:

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and obj.compression == "gzip":
                out[name] = obj[()]

        f.visititems(visit)
    return out


def write(path: Path, data: dict, level: int) -> float:
    start = time.process_time()
    with h5py.File(path, "w") as f:
        for name, arr in data.items():
            f.create_dataset(name, data=arr, compression="gzip", compression_opts=level, shuffle=True)
    return time.process_time() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/collision")
    ap.add_argument("--files", type=int, default=40, help="maps used, evenly spaced over the run")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    maps = sorted((Path(args.out) / "maps").glob("map_*.hdf5"))
    if not maps:
        sys.exit(f"{args.out}: no maps/map_*.hdf5 (run python -m render {args.out} first)")
    chosen = [maps[int(round(k))] for k in np.linspace(0, len(maps) - 1, min(args.files, len(maps)))]
    data = [layers(p) for p in chosen]
    raw = sum(a.nbytes for d in data for a in d.values())
    cpu = {level: [] for level in LEVELS}
    size = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeat):
            for level in LEVELS if r % 2 == 0 else LEVELS[::-1]:
                total, nbytes = 0.0, 0
                for k, d in enumerate(data):
                    path = Path(tmp) / f"m{level}_{k}.hdf5"
                    total += write(path, d, level)
                    nbytes += path.stat().st_size
                    if r == 0:
                        back = layers(path)
                        assert all(np.array_equal(back[n], d[n], equal_nan=True) for n in d), path
                cpu[level].append(total / len(data))
                size[level] = nbytes
    print(
        f"{args.out}: {len(data)} of {len(maps)} maps, {raw / len(data) / 1e6:.2f} MB of float32 each; "
        f"median of {args.repeat}"
    )
    print("level  CPU s/file  MB/file  size/raw  size/level 1")
    for level in LEVELS:
        print(
            f"{level:5d}  {np.median(cpu[level]):10.3f}  {size[level] / len(data) / 1e6:7.2f}  "
            f"{size[level] / raw:8.3f}  {size[level] / size[1]:12.3f}"
        )


if __name__ == "__main__":
    main()
