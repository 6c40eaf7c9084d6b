"""SPH maps of particle frames: surface density, thin-slice density, mass-weighted means.

    grid = MapGrid.square_pixels(centre=(0, 0), width=4e8, height=2.25e8, nx=1280, ny=720)
    sigma = surface_density(points, masses, h, grid)                # kg/m^2, shape (nx, ny)
    sigma, means = projected_maps(points, masses, h, grid, {"internal_energy": u})

The sums are Warp kernels (render/map_kernels.py), the same code on the CPU and on a GPU. A map
integrates exactly to the mass in its field (see map_kernels.project_particles); on the CPU the
particles are split over host threads, each into its own array, summed at the end.

Projection axis: ``"z"`` gives the face-on x-y map, ``"y"`` the x-z map, ``"x"`` the y-z map; the
map's first array axis is the first image axis (x for "z" and "y").
"""

from __future__ import annotations

import functools
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

IMAGE_AXES = {"z": (0, 1, 2), "y": (0, 2, 1), "x": (1, 2, 0)}  # (image x, image y, line of sight)
AXIS_NAMES = "xyz"
TABLE_SIZE = 8192  # intervals of q^2 on [0, 4]; linear interpolation error < 1e-7 of F(0)
RENORMALISE_BELOW = 16.0  # pixels: explicit normalisation for supports (2h) narrower than this;
# above it the pixel sum of W_2 equals 1/h^2 to better than 1e-6
COARSEN_ABOVE = 32.0  # pixels: a support radius 2h wider than this is evaluated on a coarser
# level (project); interpolation error < 2.8 / 16^2 = 1.1 % of such a
# particle's central value, none for the particles below it
MAX_LEVEL = 30  # the coarsest level (pixels 2^30 times as large); a particle wider still
# is evaluated there over more than COARSEN_ABOVE of its pixels
SPLIT_ABOVE = 4096  # particles: below this one launch is quicker than handing off to threads
ROW_PIXELS_PER_PARTICLE = 64  # per-pixel passes (interpolation, colours) are split over threads as
# if 64 pixels were one particle: from 512 x 512 pixels on


@dataclass(frozen=True)
class MapGrid:
    """A pixel grid in the plane of two coordinate axes, seen along ``axis``."""

    x_edges: np.ndarray
    y_edges: np.ndarray
    axis: str = "z"

    def __post_init__(self):
        if self.axis not in IMAGE_AXES:
            raise ValueError(f"projection axis must be x, y or z, got {self.axis!r}")
        for name in ("x_edges", "y_edges"):
            e = np.asarray(getattr(self, name), dtype=np.float64)
            if e.ndim != 1 or e.size < 2 or not np.all(np.diff(e) > 0):
                raise ValueError(f"{name} must be increasing, at least 2 values")
            d = np.diff(e)
            if not np.allclose(d, d[0], rtol=1e-9, atol=0):
                raise ValueError(f"{name} must be equally spaced")
            object.__setattr__(self, name, e)

    @classmethod
    def square_pixels(cls, centre, width: float, nx: int, ny: int, axis: str = "z") -> MapGrid:
        """``nx`` x ``ny`` square pixels, ``width`` wide, centred on ``centre`` (image x, y)."""
        d = float(width) / nx
        cx, cy = map(float, centre)
        return cls(cx + d * (np.arange(nx + 1) - nx / 2), cy + d * (np.arange(ny + 1) - ny / 2), axis)

    @property
    def shape(self) -> tuple[int, int]:
        return self.x_edges.size - 1, self.y_edges.size - 1

    @property
    def pixel(self) -> tuple[float, float]:
        """(dx, dy) in length units."""
        return float(self.x_edges[1] - self.x_edges[0]), float(self.y_edges[1] - self.y_edges[0])

    @property
    def axes(self) -> tuple[int, int, int]:
        """Indices of (image x, image y, line of sight) among x, y, z."""
        return IMAGE_AXES[self.axis]

    @property
    def axis_labels(self) -> tuple[str, str]:
        a, b, _ = self.axes
        return AXIS_NAMES[a], AXIS_NAMES[b]

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Mask of the points whose projection lies inside the field."""
        a, b, _ = self.axes
        p = np.asarray(points)
        return (
            (p[:, a] >= self.x_edges[0])
            & (p[:, a] < self.x_edges[-1])
            & (p[:, b] >= self.y_edges[0])
            & (p[:, b] < self.y_edges[-1])
        )

    def pixel_centres(self) -> tuple[np.ndarray, np.ndarray]:
        return 0.5 * (self.x_edges[1:] + self.x_edges[:-1]), 0.5 * (self.y_edges[1:] + self.y_edges[:-1])


def cubic_spline_3d_shape(r: np.ndarray) -> np.ndarray:
    """sigma_3 f(r) of the cubic spline for h = 1 (docs/physics.md eqs. 1, 5)."""
    r = np.asarray(r, dtype=np.float64)
    f = np.where(r < 1.0, 2.0 / 3.0 - r * r + 0.5 * r**3, np.where(r < 2.0, (2.0 - r) ** 3 / 6.0, 0.0))
    return 1.5 / np.pi * f


@functools.lru_cache(maxsize=1)
def projected_kernel_table(size: int = TABLE_SIZE) -> np.ndarray:
    """F(q) = integral of W_3(sqrt(q^2 + s^2), 1) ds over the line of sight, at q^2 = 4 k / size.

    48-point Gauss-Legendre on each piece of the integrand (split where r = sqrt(q^2 + s^2) = 1,
    the spline's kink); each piece is smooth, and the rule agrees with adaptive quadrature to
    round-off (tests/test_maps.py).
    """
    nodes, wts = np.polynomial.legendre.leggauss(48)
    q = np.sqrt(np.linspace(0.0, 4.0, size + 1))
    out = np.zeros(size + 1)
    for k, qk in enumerate(q[:-1]):
        s_max = np.sqrt(4.0 - qk * qk)
        cuts = [0.0, np.sqrt(1.0 - qk * qk), s_max] if qk < 1.0 else [0.0, s_max]
        total = 0.0
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            s = 0.5 * (b - a) * nodes + 0.5 * (a + b)
            total += 0.5 * (b - a) * float(np.sum(wts * cubic_spline_3d_shape(np.sqrt(qk * qk + s * s))))
        out[k] = 2.0 * total
    return out


# --- launching ----------------------------------------------------------------------------------
def _threads(device: str, n: int) -> int:
    from warpsph.model.parallel import available_threads

    if not str(device).startswith("cpu") or n < SPLIT_ABOVE:
        return 1
    return max(1, min(available_threads(), n // (SPLIT_ABOVE // 2)))


def split_rows(nx: int, ny: int, device: str) -> list[tuple[int, int]]:
    """Disjoint ranges of an (nx, ny) image's rows, one per host thread (one range on a GPU, or
    for images too small to pay for the hand-off)."""
    rows = np.linspace(0, nx, _threads(device, nx * ny // ROW_PIXELS_PER_PARTICLE) + 1).astype(int)
    return [(int(a), int(b)) for a, b in zip(rows[:-1], rows[1:], strict=True)]


@functools.lru_cache(maxsize=None)
def _pool(workers: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(workers, thread_name_prefix="render-maps")


def side_by_side(calls) -> None:
    """Run ``calls`` at once, the first on this thread and each other on a thread of a pool kept
    for the process (a Warp CPU launch releases the GIL)."""
    futures = [_pool(len(calls) - 1).submit(c) for c in calls[1:]] if len(calls) > 1 else []
    try:
        calls[0]()
    finally:
        for f in futures:
            f.result()


def _scatter_into(kernel, first: int, n: int, shape: tuple, args_before_first: list, device: str):
    """Launch ``kernel`` over particles first .. first + n - 1 into zeroed outputs of ``shape``;
    returns their sum as one Warp array (on the CPU each host thread fills its own array, summed
    in a fixed order, so the result does not depend on timing)."""
    import warp as wp

    parts = _threads(device, n)
    bounds = np.linspace(first, first + n, parts + 1).astype(int)
    outs = [None] * parts

    def launch(p):
        outs[p] = wp.zeros(shape, dtype=wp.float64, device=device)
        count = int(bounds[p + 1] - bounds[p])
        if count:
            wp.launch(kernel, dim=count, inputs=[*args_before_first, int(bounds[p]), outs[p]], device=device)
        wp.synchronize_device(device)

    side_by_side([lambda p=p: launch(p) for p in range(parts)])
    if parts > 1:  # CPU arrays: numpy views of the same memory
        total = outs[0].numpy()
        for o in outs[1:]:
            total += o.numpy()
    return outs[0]


def _scatter(kernel, n: int, shape: tuple, args_before_first: list, device: str) -> np.ndarray:
    """Launch ``kernel`` over n particles into zeroed outputs of ``shape`` and return their sum."""
    return _scatter_into(kernel, 0, n, shape, args_before_first, device).numpy()


def _particles(points, h, device):
    import warp as wp

    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    hh = np.ascontiguousarray(np.asarray(h, dtype=np.float64).ravel())
    if hh.size != pts.shape[0]:
        raise ValueError(f"{hh.size} smoothing lengths for {pts.shape[0]} particles")
    return wp.array(pts, dtype=wp.vec3d, device=device), wp.array(hh, dtype=wp.float64, device=device), pts.shape[0]


def _weights(columns, n, device):
    import warp as wp

    w = np.ascontiguousarray(
        np.stack([np.broadcast_to(np.asarray(c, dtype=np.float64), (n,)) for c in columns], axis=1)
    )
    return wp.array(w, dtype=wp.float64, device=device)


def map_levels(h, grid: MapGrid, coarsen_above: float | None = COARSEN_ABOVE) -> np.ndarray:
    """The level of each particle: the smallest L >= 0 at which its support radius 2h spans at
    most ``coarsen_above`` pixels of size 2^L times the grid's (all 0 when ``coarsen_above`` is
    None: every particle evaluated at every pixel)."""
    h = np.asarray(h, dtype=np.float64)
    if coarsen_above is None:
        return np.zeros(h.shape, dtype=np.int64)
    r = 2.0 * np.where(np.isfinite(h) & (h > 0), h, 0.0) / min(grid.pixel)
    with np.errstate(divide="ignore"):
        need = np.ceil(np.log2(np.maximum(r, 1e-300) / float(coarsen_above)))
    return np.clip(need, 0, MAX_LEVEL).astype(np.int64)


def project(
    points, h, columns, grid: MapGrid, device: str = "cpu", coarsen_above: float | None = COARSEN_ABOVE
) -> np.ndarray:
    """sum_j c_j W_2(|R - R_j|, h_j) for each column c of ``columns``: (len(columns), nx, ny).

    Particles whose support radius 2h spans more than ``coarsen_above`` pixels are evaluated on a
    coarser level instead (map_levels: pixels 2^L times as large, where the support spans
    coarsen_above / 2 .. coarsen_above of them) and the level is added bilinearly interpolated
    at the pixel centres. That keeps the work per particle below pi coarsen_above^2 pixels and
    the integral exact; the pointwise error it brings is the interpolation's, at most 2.8 / r^2
    of the particle's central value for a support radius of r > coarsen_above / 2 coarse pixels
    (docs/rendering.md). ``coarsen_above=None``: every particle at every pixel.
    """
    import warp as wp

    from render.map_kernels import add_coarse_level, project_particles

    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    hh = np.asarray(h, dtype=np.float64).ravel()
    if hh.size != pts.shape[0]:
        raise ValueError(f"{hh.size} smoothing lengths for {pts.shape[0]} particles")
    n, nq = pts.shape[0], len(columns)
    if n == 0:
        return np.zeros((nq, *grid.shape))
    level = map_levels(hh, grid, coarsen_above)
    order = np.argsort(level, kind="stable")  # particles grouped by level
    counts = np.bincount(level, minlength=1)
    cols = [np.broadcast_to(np.asarray(c, dtype=np.float64), (n,))[order] for c in columns]
    pos, hd, _ = _particles(pts[order], hh[order], device)
    weights = _weights(cols, n, device)
    table = wp.array(projected_kernel_table(), dtype=wp.float64, device=device)
    ax, ay, _ = grid.axes
    dx, dy = grid.pixel
    nx, ny = grid.shape

    def deposit(first, count, x0, y0, f, shape):
        args = [pos, hd, weights, ax, ay, x0, y0, f * dx, f * dy, table, RENORMALISE_BELOW]
        return _scatter_into(project_particles, first, count, (nq, *shape), args, device)

    out = deposit(0, int(counts[0]), float(grid.x_edges[0]), float(grid.y_edges[0]), 1, (nx, ny))
    first = int(counts[0])
    for lev in range(1, counts.size):
        count = int(counts[lev])
        if count == 0:
            continue
        f = 2**lev  # a margin of one coarse pixel on every side
        coarse = deposit(
            first,
            count,
            float(grid.x_edges[0]) - f * dx,
            float(grid.y_edges[0]) - f * dy,
            f,
            (-(-nx // f) + 2, -(-ny // f) + 2),
        )
        first += count
        side_by_side(
            [
                lambda a=a, b=b: (
                    wp.launch(add_coarse_level, dim=b - a, inputs=[coarse, f, a, out], device=device),
                    wp.synchronize_device(device),
                )
                for a, b in split_rows(nx, ny, device)
            ]
        )
    return out.numpy()


def surface_density(
    points, masses, h, grid: MapGrid, device: str = "cpu", coarsen_above: float | None = COARSEN_ABOVE
) -> np.ndarray:
    """Sigma(x, y) = sum_j m_j W_2(|R - R_j|, h_j), mass per area, shape (nx, ny) (see project)."""
    return project(points, h, [masses], grid, device, coarsen_above)[0]


def projected_maps(
    points,
    masses,
    h,
    grid: MapGrid,
    means: dict | None = None,
    device: str = "cpu",
    coarsen_above: float | None = COARSEN_ABOVE,
):
    """(Sigma, {name: mass-weighted line-of-sight mean of that array}) in one pass.

    The mean of q is sum_j m_j q_j W_2 / sum_j m_j W_2; NaN where no particle reaches.
    """
    means = means or {}
    maps = project(
        points,
        h,
        [masses, *(np.asarray(masses) * np.asarray(v, dtype=np.float64) for v in means.values())],
        grid,
        device,
        coarsen_above,
    )
    sigma = maps[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {name: np.where(sigma > 0, maps[k + 1] / sigma, np.nan) for k, name in enumerate(means)}
    return sigma, out


def slice_density(
    points, masses, h, grid: MapGrid, offset: float = 0.0, device: str = "cpu", columns=None
) -> np.ndarray:
    """rho(x, y, z0) = sum_j m_j W_3 at the plane ``offset`` along the line of sight, (nx, ny).

    With ``columns`` (a list of per-particle arrays) the same sum with those weights, stacked.
    """
    from render.map_kernels import slice_particles

    pos, hh, n = _particles(points, h, device)
    cols = [masses] if columns is None else list(columns)
    if n == 0:
        return np.zeros((len(cols), *grid.shape)) if columns is not None else np.zeros(grid.shape)
    ax, ay, az = grid.axes
    dx, dy = grid.pixel
    args = [
        pos,
        hh,
        _weights(cols, n, device),
        ax,
        ay,
        az,
        float(offset),
        float(grid.x_edges[0]),
        float(grid.y_edges[0]),
        dx,
        dy,
    ]
    out = _scatter(slice_particles, n, (len(cols), *grid.shape), args, device)
    return out if columns is not None else out[0]


def density_grid(points, masses, h, origin, spacing: float, shape: tuple[int, int, int], device: str = "cpu"):
    """rho at the voxel centres origin + (i + 1/2) spacing, shape ``shape`` (x, y, z)."""
    import warp as wp

    from render.map_kernels import grid_particles

    pos, hh, n = _particles(points, h, device)
    if n == 0:
        return np.zeros(shape)
    m = wp.array(np.ascontiguousarray(np.asarray(masses, dtype=np.float64).ravel()), dtype=wp.float64, device=device)
    args = [pos, hh, m, wp.vec3d(*map(float, origin)), float(spacing)]
    return _scatter(grid_particles, n, tuple(int(s) for s in shape), args, device)
