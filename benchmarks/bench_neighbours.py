"""Benchmark (not a test): what one neighbour candidate costs, and whether the grid is to blame.

    python benchmarks/bench_neighbours.py [--particles 50000] [--repeat 3]

On the initial state of scenes/collision.yaml with 2 x --particles particles (unrelaxed, float64,
adaptive h as the scene has it), one thread (a single launch), each particle enumerates the
candidates of a query out to 2 h_i and counts those inside, read from the cell-ordered
positions (neighbours.NeighbourGrid), four ways:

  wp.HashGrid        the simulation's sorted grid (cells: the support of the median h)
  own cell loops     the same cells from a hand-written cell list (radix-sorted keys, start/end
                     per cell, three nested loops over the cells the query box touches)
  grid, cells x f    wp.HashGrid with cells f = 0.75 and 0.5 times as wide (more cells, fewer
                     candidates)

All four must count the same pairs. Prints seconds per pass and nanoseconds per candidate.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--particles", type=int, default=50000, help="particles per planet")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    os.environ.setdefault("WARP_CACHE_PATH", str(ROOT / ".warp_cache"))
    import warp as wp

    wp.config.quiet = True
    import warpsph
    from warpsph.config.scene import load_scene

    @wp.kernel
    def cell_keys(
        points: wp.array(dtype=wp.vec3d),
        inv: wp.float64,
        dx: int,
        dy: int,
        dz: int,
        keys: wp.array(dtype=wp.int32),
        values: wp.array(dtype=wp.int32),
    ):
        i = wp.tid()
        x = points[i]
        cx = int(wp.floor(x[0] * inv)) % dx
        cy = int(wp.floor(x[1] * inv)) % dy
        cz = int(wp.floor(x[2] * inv)) % dz
        if cx < 0:
            cx += dx
        if cy < 0:
            cy += dy
        if cz < 0:
            cz += dz
        keys[i] = (cz * dy + cy) * dx + cx
        values[i] = i

    @wp.kernel
    def cell_ranges(
        keys: wp.array(dtype=wp.int32), n: int, start: wp.array(dtype=wp.int32), end: wp.array(dtype=wp.int32)
    ):
        k = wp.tid()
        c = keys[k]
        if k == 0 or keys[k - 1] != c:
            start[c] = k
        if k == n - 1 or keys[k + 1] != c:
            end[c] = k + 1

    @wp.kernel
    def own_loops(
        points: wp.array(dtype=wp.vec3d),
        sorted_points: wp.array(dtype=wp.vec3d),
        h: wp.array(dtype=wp.float64),
        inv: wp.float64,
        dx: int,
        dy: int,
        dz: int,
        start: wp.array(dtype=wp.int32),
        end: wp.array(dtype=wp.int32),
        inside: wp.array(dtype=int),
        candidates: wp.array(dtype=int),
    ):
        i = wp.tid()
        xi = points[i]
        r = wp.float64(2.0) * h[i]
        r2 = r * r
        x0 = int(wp.floor((xi[0] - r) * inv))
        x1 = int(wp.floor((xi[0] + r) * inv))
        y0 = int(wp.floor((xi[1] - r) * inv))
        y1 = int(wp.floor((xi[1] + r) * inv))
        z0 = int(wp.floor((xi[2] - r) * inv))
        z1 = int(wp.floor((xi[2] + r) * inv))
        count = int(0)
        seen = int(0)
        for z in range(z0, z1 + 1):
            zz = z % dz
            if zz < 0:
                zz += dz
            for y in range(y0, y1 + 1):
                yy = y % dy
                if yy < 0:
                    yy += dy
                for x in range(x0, x1 + 1):
                    xx = x % dx
                    if xx < 0:
                        xx += dx
                    cell = (zz * dy + yy) * dx + xx
                    for k in range(start[cell], end[cell]):
                        d = xi - sorted_points[k]
                        seen += 1
                        if wp.dot(d, d) < r2:
                            count += 1
        inside[i] = count
        candidates[i] = seen

    @wp.kernel
    def grid_query(
        grid: wp.uint64,
        points: wp.array(dtype=wp.vec3d),
        sorted_points: wp.array(dtype=wp.vec3d),
        h: wp.array(dtype=wp.float64),
        inside: wp.array(dtype=int),
        candidates: wp.array(dtype=int),
    ):
        i = wp.tid()
        xi = points[i]
        r = wp.float64(2.0) * h[i]
        r2 = r * r
        query = wp.hash_grid_query(grid, xi, r)
        k = int(0)
        count = int(0)
        seen = int(0)
        while wp.hash_grid_query_next(query, k):
            d = xi - sorted_points[k]
            seen += 1
            if wp.dot(d, d) < r2:
                count += 1
        inside[i] = count
        candidates[i] = seen

    n = args.particles
    overrides = {
        "initial.bodies": [{"particles": n}, {"particles": n}],
        "initial.relax.dynamical_times": 0,
        "initial.relax.cache": False,
        "gravity.method": "tree",
    }
    sim = warpsph.Simulation(load_scene(ROOT / "scenes" / "collision.yaml", overrides))
    model, st = sim.model, sim.state
    model.rhs(st.Y, st.F)
    grid = model.grid
    N = st.count
    dx, dy, dz = grid.dims
    inv = 1.0 / grid.cell_size
    keys = wp.zeros(2 * N, dtype=wp.int32)
    values = wp.zeros(2 * N, dtype=wp.int32)
    wp.launch(cell_keys, dim=N, inputs=[st.points, inv, dx, dy, dz, keys, values])
    wp.utils.radix_sort_pairs(keys, values, N)
    start = wp.zeros(dx * dy * dz, dtype=wp.int32)
    end = wp.zeros(dx * dy * dz, dtype=wp.int32)
    wp.launch(cell_ranges, dim=N, inputs=[keys, N, start, end])
    own_sorted = wp.array(st.points.numpy()[values.numpy()[:N]], dtype=wp.vec3d)
    inside = wp.zeros(N, dtype=int)
    candidates = wp.zeros(N, dtype=int)

    def seconds(launch):
        launch()
        wp.synchronize()
        t0 = time.perf_counter()
        for _ in range(args.repeat):
            launch()
        wp.synchronize()
        return (time.perf_counter() - t0) / args.repeat

    print(
        f"scenes/collision.yaml initial state, {N} particles, one thread, query 2 h_i; "
        f"grid cell {grid.cell_size / np.median(st.smoothing_length.numpy()):.2f} median h"
    )
    print("| enumeration | s / pass | candidates / particle | inside / particle | ns / candidate |")
    print("|---|---|---|---|---|")
    reference = None
    rows = [
        (
            "wp.HashGrid (the simulation's)",
            lambda: wp.launch(
                grid_query,
                dim=N,
                inputs=[grid.sorted_id, st.points, grid.sorted_points, st.smoothing_length, inside, candidates],
            ),
        ),
        (
            "own cell loops, same cells",
            lambda: wp.launch(
                own_loops,
                dim=N,
                inputs=[st.points, own_sorted, st.smoothing_length, inv, dx, dy, dz, start, end, inside, candidates],
            ),
        ),
    ]
    for factor in (0.75, 0.5):
        g = wp.HashGrid(*(int(np.ceil(d / factor)) for d in grid.dims), dtype=wp.float64)
        g.build(grid.sorted_points, grid.cell_size * factor)
        rows.append(
            (
                f"wp.HashGrid, cells x {factor}",
                lambda g=g: wp.launch(
                    grid_query,
                    dim=N,
                    inputs=[wp.uint64(g.id), st.points, grid.sorted_points, st.smoothing_length, inside, candidates],
                ),
            )
        )
    for name, launch in rows:
        t = seconds(launch)
        found, seen = inside.numpy().copy(), candidates.numpy()
        reference = found if reference is None else reference
        same = "" if np.array_equal(found, reference) else " (DIFFERENT PAIRS)"
        print(
            f"| {name}{same} | {t:.3f} | {seen.mean():.0f} | {found.mean():.1f} | {t / seen.sum() * 1e9:.2f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
