"""What a map movie shows: the field of view over the whole run, the colour range, the colours
(log surface density; bodies blended by their mass fraction), the scale bar and the key moments.

Pure numpy (and matplotlib's colour maps); drawing is render/map_scene.py.
"""

from __future__ import annotations

import csv
import functools
import math
from dataclasses import dataclass

import numpy as np

from render.errors import RenderError
from render.maps import IMAGE_AXES, MapGrid

MASS_IN_VIEW = 0.99  # the field keeps at least this mass fraction of every frame
FIELD_MARGIN = 1.05  # extra room around the box that holds it
# Body colours as ramps from black (faint) through the body's hue to a light tint (dense) that
# keeps the hue, so the two cores stay distinguishable.
BODY_RAMPS = (
    ("#000000", "#0a2160", "#2f74e0", "#7fb6ff", "#c9e4ff"),  # body 0: blue
    ("#000000", "#5a1c02", "#d9620b", "#ffa64d", "#ffe2bf"),  # body 1: orange
    ("#000000", "#0d4a1c", "#2fae4f", "#9be8a8", "#f0fff2"),  # body 2: green
    ("#000000", "#4a0d4a", "#ae2fae", "#e89be8", "#fff0ff"),  # body 3: magenta
)
DENSITY_CMAP = "inferno"
MEAN_CMAP = "viridis"


# --- field of view ------------------------------------------------------------------------------
def mass_box(points: np.ndarray, masses: np.ndarray, axes: tuple[int, ...], keep: float = MASS_IN_VIEW) -> np.ndarray:
    """(2, len(axes)) box that holds at least ``keep`` of the mass: on each of the k axes the
    mass quantiles (1 - keep) / (2 k) and 1 - that, so at most 1 - keep lies outside in all."""
    tail = (1.0 - keep) / (2 * len(axes))
    out = np.empty((2, len(axes)))
    w = np.asarray(masses, dtype=np.float64)
    for c, a in enumerate(axes):
        x = np.asarray(points[:, a], dtype=np.float64)
        order = np.argsort(x, kind="stable")
        cum = np.cumsum(w[order]) / w.sum()
        out[0, c] = x[order][min(np.searchsorted(cum, tail, side="left"), x.size - 1)]
        out[1, c] = x[order][min(np.searchsorted(cum, 1.0 - tail, side="left"), x.size - 1)]
    return out


@dataclass(frozen=True)
class Field:
    """The view of every frame: per frame, one MapGrid per panel, all with the same metres per pixel."""

    grids: list[tuple[MapGrid, ...]]
    min_mass_in_view: float  # the smallest mass fraction inside a panel over the frames

    @property
    def largest(self) -> tuple[MapGrid, ...]:
        return max(self.grids, key=lambda g: g[0].pixel[0])


FOLLOW_FRAMES = 12  # the follow camera's smoothing half-window, in frames


def _window(values: np.ndarray, k: int, how) -> np.ndarray:
    n = len(values)
    return np.array([how(values[max(0, i - k) : i + k + 1]) for i in range(n)])


def choose_field(frames, projections: tuple[str, ...], panel_pixels: tuple[int, int], follow: bool = True) -> Field:
    """Panels of ``panel_pixels`` (w, h), one per projection axis, square pixels of one size,
    sharing the first image axis, such that every frame keeps MASS_IN_VIEW of its particles' mass
    inside each panel with the kernel support of a typical particle (2 h, the mass-weighted
    median) around it. (Taking every particle's own support instead doubles the collision's view
    for the few largest, faintest particles; the maps' integrals, reported by the renderer, show
    what is in view.)

    ``follow``: the view moves and zooms with the frames, smoothly (centre: a moving average
    over +-FOLLOW_FRAMES frames; size: the largest need within the window, averaged over it in
    log, which is never below any frame's own need). Otherwise one view for all frames.
    ``frames``: iterable of (points, masses, smoothing_length)."""
    lows, highs, kept = [], [], []
    for points, masses, h in frames:
        order = np.argsort(h)
        cum = np.cumsum(masses[order]) / np.sum(masses)
        pad = 2.0 * float(h[order][np.searchsorted(cum, 0.5)])
        lo, hi = [], []
        for p in projections:
            a, b, _ = IMAGE_AXES[p]
            box = mass_box(points, masses, (a, b))
            lo.append(box[0] - pad)
            hi.append(box[1] + pad)
        lows.append(lo)
        highs.append(hi)
        kept.append((points, masses))
    if not kept:
        raise RenderError("no frames to map")
    lows, highs = np.array(lows), np.array(highs)  # (frames, panels, 2)
    if not (np.all(np.isfinite(lows)) and np.all(np.isfinite(highs))):
        raise RenderError("no finite particle positions in the frames")
    # one first axis for all panels
    lows[:, :, 0] = lows[:, :, 0].min(axis=1, keepdims=True)
    highs[:, :, 0] = highs[:, :, 0].max(axis=1, keepdims=True)
    if not follow:
        lows[:] = lows.min(axis=0)
        highs[:] = highs.max(axis=0)
    centre = 0.5 * (lows + highs)
    if follow:
        centre = np.stack(
            [_window(centre[:, p, a], FOLLOW_FRAMES, np.mean) for p in range(len(projections)) for a in range(2)],
            axis=1,
        ).reshape(centre.shape)
    npx = np.array(panel_pixels, dtype=np.float64)
    half_need = np.maximum(highs - centre, centre - lows)  # what each frame needs around its centre
    need = FIELD_MARGIN * np.max(2.0 * half_need / npx, axis=(1, 2))  # metres per pixel
    if follow:
        need = np.exp(_window(np.log(_window(need, FOLLOW_FRAMES, np.max)), FOLLOW_FRAMES, np.mean))
    grids = [
        tuple(
            MapGrid.square_pixels(centre[k, c], need[k] * npx[0], *panel_pixels, axis=p)
            for c, p in enumerate(projections)
        )
        for k in range(len(kept))
    ]
    fraction = min(
        float(np.sum(m[g.contains(pts)]) / np.sum(m)) for (pts, m), gs in zip(kept, grids, strict=True) for g in gs
    )
    return Field(grids, fraction)


# --- colours --------------------------------------------------------------------------------------
def log_level(sigma: np.ndarray, clim: tuple[float, float]) -> np.ndarray:
    """log10(Sigma) scaled to 0..1 over ``clim`` (0 where Sigma <= lo or no particle reaches)."""
    lo, hi = clim
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = np.log10(np.maximum(np.asarray(sigma, dtype=np.float64), lo))
        s = (s - math.log10(lo)) * (1.0 / (math.log10(hi) - math.log10(lo)))
    return np.clip(np.nan_to_num(s, nan=0.0), 0.0, 1.0)


def _ramp(colours) -> np.ndarray:
    """A 256-entry RGB table (float 0..1) through ``colours``."""
    from matplotlib.colors import LinearSegmentedColormap

    return LinearSegmentedColormap.from_list("ramp", list(colours))(np.linspace(0, 1, 256))[:, :3]


@functools.lru_cache(maxsize=None)
def body_ramp(body: int) -> np.ndarray:
    return _ramp(BODY_RAMPS[body % len(BODY_RAMPS)])


def cmap_table(name: str) -> np.ndarray:
    import matplotlib

    try:
        cmap = matplotlib.colormaps[name]
    except KeyError:
        raise RenderError(f"--cmap {name!r} is not a matplotlib colour map") from None
    return cmap(np.linspace(0, 1, 256))[:, :3]


def _lookup(table: np.ndarray, level: np.ndarray) -> np.ndarray:
    return table[np.clip((level * 255.0 + 0.5).astype(np.int32), 0, 255)]


def colour_density(level: np.ndarray, table: np.ndarray) -> np.ndarray:
    """(nx, ny, 3) uint8: a colour map of the level."""
    return (_lookup(table, level) * 255.0 + 0.5).astype(np.uint8)


def colour_image(
    maps: np.ndarray, clim: tuple[float, float], tables: list[np.ndarray], bodies: bool, device: str = "cpu"
) -> np.ndarray:
    """(ny, nx, 3) uint8, row 0 at the bottom (the texture layout of render/map_scene.py), of a
    frame's projected maps (render.maps.project: Sigma, then Sigma_b for all bodies but the
    last): log Sigma over ``clim`` in ``tables[0]`` (256 x 3, 0..1), or with ``bodies`` each
    body's table weighted by its share of Sigma on the line of sight (render/colour_kernels.py)."""
    import warp as wp

    from render.colour_kernels import BLOCK, colour_maps
    from render.maps import side_by_side, split_rows

    maps = np.ascontiguousarray(maps, dtype=np.float64)
    lo, hi = clim
    out = wp.empty((maps.shape[2], maps.shape[1], 3), dtype=wp.uint8, device=device)
    tab = wp.array(np.stack([np.asarray(t, dtype=np.float32) for t in tables]), dtype=wp.float32, device=device)
    args = [
        wp.array(maps, dtype=wp.float64, device=device, copy=False),
        math.log10(lo),
        1.0 / (math.log10(hi) - math.log10(lo)),
        len(tables) if bodies else 0,
        tab,
    ]
    side_by_side(
        [
            lambda a=a, b=b: (
                wp.launch(colour_maps, dim=-(-(b - a) // BLOCK), inputs=[*args, a, b, out], device=device),
                wp.synchronize_device(device),
            )
            for a, b in split_rows(maps.shape[1], maps.shape[2], device)
        ]
    )
    return out.numpy()


class SigmaRange:
    """One log range for a movie: the top is the largest Sigma of any frame; the bottom is the
    level below which LOW_MASS of the mapped mass lies (summed over the frames), so faint tails
    that hold mass are shown and empty space is black; at most DECADES decades."""

    LOW_MASS = 0.002
    DECADES = 6.0
    BINS = np.linspace(-30.0, 40.0, 3501)  # log10 Sigma, 0.02 dex

    def __init__(self):
        self.hist = np.zeros(self.BINS.size - 1)
        self.top = 0.0

    def add(self, sigma: np.ndarray) -> None:
        """Count a map's pixels (every second one along each axis: a histogram needs no more)."""
        self.top = max(self.top, float(np.max(sigma, initial=0.0)))
        s = sigma[::2, ::2]
        s = s[s > 0]
        if s.size == 0:
            return
        self.hist += np.histogram(np.log10(s), bins=self.BINS, weights=s)[0]

    def clim(self) -> tuple[float, float]:
        if not self.top > 0:
            raise RenderError("the maps are empty: no particle lies in the field of view")
        cum = np.cumsum(self.hist) / self.hist.sum()
        lo = 10.0 ** self.BINS[np.searchsorted(cum, self.LOW_MASS)]
        lo = max(lo, self.top * 10.0**-self.DECADES)
        return float(lo), float(self.top)


# --- scale bar ------------------------------------------------------------------------------------
def scale_bar(metres_per_pixel: float, panel_width_px: int, length_unit: str = "m") -> tuple[int, str]:
    """(length in pixels, label) of a 1-2-5 bar about a fifth of the panel wide, labelled in km
    for SI runs."""
    target = 0.2 * panel_width_px * metres_per_pixel
    exp = math.floor(math.log10(target))
    length = max(m * 10.0**exp for m in (1, 2, 5) if m * 10.0**exp <= target)
    return int(round(length / metres_per_pixel)), length_text(length, length_unit)


def length_text(length: float, length_unit: str = "m") -> str:
    """'100,000 km' for SI runs (km from 1 km on), else the number and the run's length unit."""
    if length_unit == "m" and length >= 1e3:
        value, unit = length / 1e3, "km"
    else:
        value, unit = length, length_unit if length_unit not in ("", "1") else ""
    text = f"{value:,.0f}" if value >= 1 and abs(value - round(value)) < 1e-9 * value else f"{value:.3g}"
    return f"{text} {unit}".strip()


# --- key moments ----------------------------------------------------------------------------------
def read_diagnostics(path) -> list[dict]:
    try:
        with open(path, newline="") as f:
            rows = [{k: float(v) for k, v in r.items() if v not in ("", None)} for r in csv.DictReader(f)]
    except (OSError, ValueError) as exc:
        raise RenderError(f"{path}: not a readable diagnostics table ({exc})") from None
    return rows


def collision_moments(rows: list[dict]) -> dict[str, float]:
    """Times of 'contact' (the first closest approach of the two bodies' centres of mass),
    'max_separation' (the widest separation after it) and 'end', from diagnostics rows with
    centre_x/y/z_body0 and _body1. Empty when the table has no two bodies' centres."""
    keys = [f"centre_{a}_body{b}" for b in (0, 1) for a in "xyz"]
    if not rows or not all(k in rows[0] for k in keys):
        return {}
    t = np.array([r["time"] for r in rows])
    c0 = np.array([[r[f"centre_{a}_body0"] for a in "xyz"] for r in rows])
    c1 = np.array([[r[f"centre_{a}_body1"] for a in "xyz"] for r in rows])
    d = np.linalg.norm(c1 - c0, axis=1)
    out = {"end": float(t[-1])}
    rising = np.nonzero(np.diff(d) > 0)[0]
    if rising.size == 0:  # still approaching at the end
        return out
    first_min = int(rising[0])
    out["contact"] = float(t[first_min])
    after = first_min + int(np.argmax(d[first_min:]))
    if after < len(d) - 1:  # a real maximum, not the end of an escape
        out["max_separation"] = float(t[after])
    return out
