"""Frames per second of the off-screen renderer at 1280x720 (not a test).

Two touching gas spheres of N particles in total (uniform random, smoothing length 1.2 x the mean
spacing), drawn with the movie renderer (fixed camera, log colour scale, colour bar, time label)
as world-space spheres (radius 0.5 h) and as points. Each frame moves the particles, so the time
includes the upload of positions and colours, the draw and reading the image back; ``--encode``
also pipes the frames to an MP4 encoder.

    python benchmarks/render_fps.py [--sizes 1000,10000,100000] [--frames 5] [--encode]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from render.colors import make_scale  # noqa: E402
from render.framing import fit_camera, robust_box  # noqa: E402
from render.scene3d import FrameRenderer, pv  # noqa: E402


def two_bodies(n: int, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    R = 1.0
    half = n // 2
    pts = []
    for k, m in enumerate((half, n - half)):
        d = rng.normal(size=(m, 3))
        d *= (R * rng.random(m) ** (1 / 3) / np.linalg.norm(d, axis=1))[:, None]
        pts.append(d + [(-1.1 if k == 0 else 1.1) * R, 0.0, 0.0])
    pos = np.concatenate(pts)
    r = np.linalg.norm(pos - np.where(pos[:, :1] < 0, [-1.1, 0, 0], [1.1, 0, 0]), axis=1)
    density = 1e4 * (1.05 - r**2)
    spacing = (2 * 4 / 3 * np.pi * R**3 / n) ** (1 / 3)
    return pos, density, np.full(n, 1.2 * spacing)


def bench(n: int, mode: str, frames: int, size, encode: bool) -> float:
    rng = np.random.default_rng(n)
    pos, density, h = two_bodies(n, rng)
    box = robust_box(pos)
    camera = fit_camera(box + np.array([[-1.0], [1.0]]) * 0.5 * h[0], size, "oblique")
    scale = make_scale("density", (5e2, 1.1e4), None, None)
    writer = None
    with FrameRenderer(size, camera, scale, "density [kg/m^3]", mode=mode) as fr:
        fr.render(pos, density, h, "t = 0.00 h")  # warm-up: builds the pipeline and shaders
        if encode:
            from render.movie import MovieWriter

            tmp = Path(tempfile.mkdtemp()) / "bench.mp4"
            writer = MovieWriter(tmp, 24, size, "mp4").__enter__()
        v = rng.normal(size=pos.shape) * 1e-3
        t0 = time.perf_counter()
        for k in range(frames):
            img = fr.render(pos + v * (k + 1), density, h, f"t = {k + 1:.2f} h")
            if writer is not None:
                writer.append(img)
        dt = time.perf_counter() - t0
        if writer is not None:
            writer.__exit__(None, None, None)
            os.unlink(writer.path)
        assert fr.mode_used == mode
    return frames / dt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1000,10000,100000")
    ap.add_argument("--modes", default="spheres,points")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--encode", action="store_true", help="include MP4 encoding")
    args = ap.parse_args(argv)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    modes = args.modes.split(",")
    size = tuple(int(v) for v in args.size.lower().split("x"))

    probe = pv.Plotter(off_screen=True, window_size=[64, 64])
    probe.screenshot(return_img=True)
    gl = probe.render_window.ReportCapabilities()
    probe.close()
    renderer = next((ln.split(":", 1)[1].strip() for ln in gl.splitlines() if "renderer string" in ln), "?")
    print(
        f"render fps at {size[0]}x{size[1]}  ({renderer}; {os.cpu_count()} CPUs; {platform.machine()}; "
        f"pyvista {pv.__version__}; {'with' if args.encode else 'without'} MP4 encoding; "
        f"{args.frames} frames after a warm-up)"
    )
    print(f"{'particles':>10} " + " ".join(f"{m + ' fps':>12}" for m in modes))
    for n in sizes:
        row = [bench(n, m, args.frames, size, args.encode) for m in modes]
        print(f"{n:>10} " + " ".join(f"{v:>12.2f}" for v in row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
