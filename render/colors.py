"""Colour scales: which quantity, log or linear, and one range fixed over a whole movie."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from render.errors import RenderError

COLOR_BY_CHOICES = ("density", "internal_energy", "pressure", "body")
LOG_QUANTITIES = {"density", "internal_energy", "pressure"}

DEFAULT_CMAP = "plasma"  # its dark end (deep blue) still shows on black
BODY_COLORS = ["#3d8bfd", "#ff8c1a"]  # body 0 blue, body 1 orange


@dataclass
class ColorScale:
    """How a quantity maps to colours; ``clim`` is in data units (not log10)."""

    quantity: str
    log: bool
    clim: tuple[float, float]
    cmap: str | list[str] = DEFAULT_CMAP
    categories: dict[int, str] = field(default_factory=dict)  # value -> label (body)

    def prepare(self, values: np.ndarray) -> np.ndarray:
        """Values ready for the mapper: float, finite, and > 0 on a log scale."""
        v = np.asarray(values, dtype=np.float64)
        lo, hi = self.clim
        v = np.where(np.isfinite(v), v, lo)
        if self.log:
            v = np.clip(v, lo, hi)
        return v

    def rgb(self, values: np.ndarray) -> np.ndarray:
        """(N, 3) uint8 colours of ``values``, from the same table and scale as the colour bar
        (matplotlib's map with 256 entries, as pyvista's bar; categories: one colour each)."""
        import matplotlib
        from matplotlib.colors import ListedColormap

        v = self.prepare(values)
        lo, hi = self.clim
        if self.categories:
            table = np.array([matplotlib.colors.to_rgb(c) for c in self.cmap])
            k = np.clip(np.floor((v - lo) / (hi - lo) * len(table)).astype(np.int64), 0, len(table) - 1)
        else:
            cmap = ListedColormap(self.cmap) if isinstance(self.cmap, list) else matplotlib.colormaps[self.cmap]
            table = cmap(np.linspace(0.0, 1.0, 256))[:, :3]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (np.log10(v) - np.log10(lo)) / (np.log10(hi) - np.log10(lo)) if self.log else (v - lo) / (hi - lo)
            k = np.clip(np.floor(np.nan_to_num(t, nan=0.0) * 256).astype(np.int64), 0, 255)
        return (table[k] * 255.0 + 0.5).astype(np.uint8)


class RangeAccumulator:
    """Collects per-frame robust ranges (0.5-99.5 percentile) and gives the whole-run range."""

    def __init__(self, quantity: str, log: bool, percentile: float = 0.5):
        self.quantity = quantity
        self.log = log
        self.percentile = percentile
        self.lo = np.inf
        self.hi = -np.inf

    def add(self, values: np.ndarray) -> None:
        v = np.asarray(values, dtype=np.float64).ravel()
        v = v[np.isfinite(v)]
        if self.log:
            v = v[v > 0]
        if v.size == 0:
            return
        lo, hi = np.percentile(v, [self.percentile, 100.0 - self.percentile]) if v.size >= 200 else (v.min(), v.max())
        self.lo = min(self.lo, float(lo))
        self.hi = max(self.hi, float(hi))

    def result(self) -> tuple[float, float]:
        if not (np.isfinite(self.lo) and np.isfinite(self.hi)):
            what = "positive finite" if self.log else "finite"
            raise RenderError(f"--color-by {self.quantity}: no {what} values in the frames")
        lo, hi = self.lo, self.hi
        if self.log:
            if hi <= lo * (1 + 1e-9):  # a uniform field: show a decade around it
                lo, hi = lo / 3.0, hi * 3.0
        elif hi <= lo:
            pad = 0.5 * abs(lo) if lo != 0 else 0.5
            lo, hi = lo - pad, hi + pad
        return float(lo), float(hi)


def make_scale(
    quantity: str, clim: tuple[float, float] | None, cmap: str | None, log: bool | None, acc=None
) -> ColorScale:
    """Build the scale for ``quantity``; ``clim`` overrides the accumulated range."""
    if quantity not in COLOR_BY_CHOICES:
        raise RenderError(f"--color-by must be one of {', '.join(COLOR_BY_CHOICES)}, got {quantity!r}")
    if quantity == "body":
        return ColorScale("body", False, (-0.5, 1.5), cmap or list(BODY_COLORS), {0: "body 0", 1: "body 1"})
    use_log = (quantity in LOG_QUANTITIES) if log is None else log
    if clim is None:
        if acc is None:
            raise RenderError("internal: no colour range")
        clim = acc.result()
    lo, hi = map(float, clim)
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise RenderError(f"--clim must be two finite numbers LO,HI with LO < HI, got {lo},{hi}")
    if use_log and lo <= 0:
        raise RenderError(f"--clim: a log colour scale needs LO > 0, got {lo}")
    return ColorScale(quantity, use_log, (lo, hi), cmap or DEFAULT_CMAP)
