"""Speed of the SPH maps and of the map movie (not a test).

1. A 1920x1080 surface-density map of 10^5 particles: two n = 2.5 polytropes of the collision's
   planets (M = 1.7507e27 kg, R = 7e7 m, 5 x 10^4 particles each) at contact distance, h as an
   SPH code sets it (2h = the distance to the 58th neighbour, 4 pi/3 (2 x 1.2)^3 = 58, the
   scenes' eta = 1.2), framed as the map movie frames them (render/map_view.choose_field), and
   in a field four times wider. The median of --repeat maps, with the CPU threads the renderer
   uses and with one thread, side by side in this run; wall and CPU seconds (the machine may be
   shared). Each as the renderer makes it (particles wider than COARSEN_ABOVE pixels on coarser
   levels) and exact (every particle at every pixel), and how far the two differ.
2. The collision's movie from an output folder (default out/collision, made by
   ``python -m warpsph scenes/collision.yaml``): ``python -m render`` on a copy of its frames in a
   temporary folder, once as by default (maps, movie, stills) and once the movie alone
   (``--movie``, no map files); with ``--baseline DIR`` the same commands from another checkout
   of the project (e.g. an earlier version) first, side by side in this run.

    python benchmarks/bench_maps.py [--out out/collision] [--repeat 5] [--skip-movie] [--baseline DIR]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from render.map_view import choose_field  # noqa: E402
from render.maps import COARSEN_ABOVE, MapGrid, surface_density  # noqa: E402
from warpsph.initial.polytrope import build_polytrope, place_particles  # noqa: E402

NEIGHBOURS = 58


def two_planets(per_body: int):
    from scipy.spatial import cKDTree

    poly = build_polytrope(2.5, 1.7507e27, 7.0e7, 6.674e-11)
    parts = []
    for k, centre in enumerate(((-7.0e7, 0.0, 0.0), (7.0e7, 0.0, 0.0))):
        x = place_particles(poly, per_body, seed=k)
        m = np.full(per_body, poly.mass / per_body)
        h = 0.5 * cKDTree(x).query(x, NEIGHBOURS)[0][:, -1]
        parts.append((x + centre, m, h))
    return tuple(np.concatenate(p) for p in zip(*parts, strict=True))


def time_map(pos, m, h, grid, repeat: int, threads: int, coarsen_above) -> tuple[float, float]:
    """Median (wall, CPU) seconds of one map with ``threads`` CPU threads."""
    os.environ["WARPSPH_THREADS"] = str(threads)
    surface_density(pos, m, h, grid, coarsen_above=coarsen_above)  # compile / warm up
    times = []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        surface_density(pos, m, h, grid, coarsen_above=coarsen_above)
        times.append((time.perf_counter() - t, time.process_time() - c))
    return tuple(float(v) for v in np.median(np.array(times), axis=0))


def time_render(out: Path, args: list[str], root: Path = ROOT) -> tuple[float, float]:
    """(wall, CPU) seconds of ``python -m render`` from checkout ``root`` on a copy of ``out``'s
    frames; CPU sums every process (the renderer, its map writer, the MP4 encoder), so it shows
    the work on a shared machine."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "run"
        copy.mkdir()
        for name in ("frames.pvd", "scene.yaml", "diagnostics.csv"):
            if (out / name).exists():
                shutil.copy(out / name, copy / name)
        shutil.copytree(out / "frames", copy / "frames")
        if (out / "snapshots").exists():  # the units come from the first snapshot
            first = sorted((out / "snapshots").glob("snapshot_*.hdf5"))[:1]
            (copy / "snapshots").mkdir()
            for p in first:
                shutil.copy(p, copy / "snapshots" / p.name)
        cmd = [sys.executable, "-m", "render", str(copy), "--no-progress", *[a.replace("{tmp}", tmp) for a in args]]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(
            cmd, check=True, cwd=root, env={**os.environ, "PYTHONPATH": str(root)}, stdout=subprocess.DEVNULL
        )
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/collision", help="collision output folder for the movie timing")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-movie", action="store_true")
    ap.add_argument("--baseline", help="another checkout of the project: its python -m render timed too")
    args = ap.parse_args()

    from warpsph.model.parallel import available_threads

    pos, m, h = two_planets(50_000)
    ((grid,),) = choose_field([(pos, m, h)], ("z",), (1920, 1080), follow=False).grids
    cores = available_threads()
    print(f"os.getloadavg() while measured: {os.getloadavg()[0]:.1f}")
    print("| what | wall | CPU |\n|---|---|---|")
    for zoom_out in (1, 4):  # the planets filling the frame, and a quarter of its width
        centre = (0.5 * (grid.x_edges[0] + grid.x_edges[-1]), 0.5 * (grid.y_edges[0] + grid.y_edges[-1]))
        g = MapGrid.square_pixels(centre, zoom_out * (grid.x_edges[-1] - grid.x_edges[0]), 1920, 1080)
        h_px = np.median(h) / g.pixel[0]
        ops = np.sum(np.pi * (2 * h / g.pixel[0]) ** 2)
        for name, coarsen in ((f"levels above {COARSEN_ABOVE:g} px", COARSEN_ABOVE), ("exact", None)):
            (t_par, c_par), (t_one, c_one) = (time_map(pos, m, h, g, args.repeat, k, coarsen) for k in (cores, 1))
            print(
                f"| 1920x1080 surface density, 1e5 particles, median h {h_px:.1f} px ({ops:.2g} kernel evaluations "
                f"exact), {name}, {cores} threads | {t_par:.3f} s | {c_par:.3f} s |"
            )
            print(f"| the same, 1 thread | {t_one:.3f} s | {c_one:.3f} s |")
        os.environ.pop("WARPSPH_THREADS", None)
        sigma, exact = (surface_density(pos, m, h, g, coarsen_above=c) for c in (COARSEN_ABOVE, None))
        bright = exact > 1e-3 * exact.max()
        print(
            f"| levels against exact: largest |difference| / largest Sigma; / Sigma where Sigma > 1e-3 of its "
            f"largest | {np.max(np.abs(sigma - exact)) / exact.max():.2e} | "
            f"{np.max(np.abs(sigma[bright] / exact[bright] - 1)):.2e} |"
        )
    print(f"| mass in the last map / mass (all in view) | {sigma.sum() * np.prod(g.pixel) / m.sum():.8f} | |")
    if not args.skip_movie:
        out = Path(args.out)
        if not (out / "frames.pvd").exists():
            print(
                f"{out}: no frames.pvd; run python -m warpsph scenes/collision.yaml first, or --skip-movie",
                file=sys.stderr,
            )
            return 2
        n = len(list((out / "frames").glob("frame_*.vtp")))
        roots = ([("baseline", Path(args.baseline).resolve())] if args.baseline else []) + [("this checkout", ROOT)]
        for label, root in roots:
            time_render(out, ["--movie", "{tmp}/movie.mp4", "--every", "80"], root)  # compiles its kernels
            full = time_render(out, [], root)
            movie = time_render(out, ["--movie", "{tmp}/movie.mp4"], root)
            print(
                f"| {label}: python -m render OUT: maps, movie, stills, {n} frames 1280x720 | {full[0]:.1f} s | "
                f"{full[1]:.1f} s |"
            )
            print(
                f"| {label}: python -m render OUT --movie M.mp4 (no map files) | {movie[0]:.1f} s | {movie[1]:.1f} s |"
            )
        print(f"os.getloadavg() after: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
