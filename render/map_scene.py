"""Off-screen pyvista drawing of map movie frames: map panels, colour bars, time, scale bar.

The window's world coordinates are its pixels (a parallel camera over 0..W x 0..H), so each map
pixel is one screen pixel. Layout, left to right: the map panels, then the colour bar column.
"""

from __future__ import annotations

import numpy as np

from render.errors import RenderError
from render.scene3d import choose_gl_backend

choose_gl_backend()
import pyvista as pv  # noqa: E402

pv.OFF_SCREEN = True


#: narrowest map panel (pixels): the colour bar keeps its column, the panels share the rest
MIN_PANEL_PX = 8
#: narrowest colour-bar column (pixels): its tick labels
MIN_BAR_PX = 120


def layout(size: tuple[int, int], n_panels: int) -> tuple[int, int, int]:
    """(panel width, panel height, colour-bar column width) in pixels for a window of ``size``;
    a window too small for ``n_panels`` panels beside the colour bar is refused (RenderError)."""
    w, h = size
    panel_w = (w - max(MIN_BAR_PX, int(0.13 * w))) // n_panels
    if panel_w < MIN_PANEL_PX:
        need = MIN_BAR_PX + n_panels * MIN_PANEL_PX
        raise RenderError(
            f"--size {w}x{h} is too narrow for {n_panels} map panel(s) beside the colour bar: "
            f"maps need a width of at least {need} pixels (or --style particles)"
        )
    return panel_w, h, w - n_panels * panel_w


def bar_ticks(clim, log: bool) -> dict[float, str]:
    """Colour-bar labels: the powers of ten inside ``clim`` (every second one beyond 6), or five
    evenly spaced values on a linear scale."""
    if not log:
        return {float(v): f"{v:.3g}" for v in np.linspace(clim[0], clim[1], 5)}
    exps = list(range(int(np.ceil(np.log10(clim[0]) - 1e-9)), int(np.floor(np.log10(clim[1]) + 1e-9)) + 1))
    step = 2 if len(exps) > 6 else 1
    return {10.0**e: f"1e{e}" for e in exps[::step]}


class MapFrameDrawer:
    """One plotter for a whole movie; :meth:`draw` returns an (H, W, 3) uint8 frame."""

    def __init__(
        self,
        size,
        n_panels: int,
        bars: list[tuple[str, np.ndarray]],
        clim,
        bar_title: str,
        panel_labels: list[str],
        log: bool = True,
    ):
        self.size = (int(size[0]), int(size[1]))
        w, h = self.size
        self.panel_w, self.panel_h, self.bar_w = layout(self.size, n_panels)
        self.plotter = pv.Plotter(off_screen=True, window_size=[w, h])
        pl = self.plotter
        # Multisampling would smooth nothing here (one map pixel per screen pixel, text drawn as
        # images, horizontal and vertical lines) and costs Mesa's software rasteriser ~6x per frame.
        pl.disable_anti_aliasing()
        pl.set_background("black")
        self._pixels = []  # per panel: the texture's (panel_h, panel_w, 3) RGB, row 0 at the bottom
        self._images = []
        for k in range(n_panels):
            x0 = k * self.panel_w
            quad = pv.PolyData(
                np.array([[x0, 0, 0], [x0 + self.panel_w, 0, 0], [x0 + self.panel_w, h, 0], [x0, h, 0]], float),
                faces=[4, 0, 1, 2, 3],
            )
            quad.active_texture_coordinates = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
            image = pv.ImageData(dimensions=(self.panel_w, self.panel_h, 1))
            pixels = np.zeros((self.panel_h * self.panel_w, 3), np.uint8)
            image.point_data.set_array(pixels, "rgb")  # VTK reads this numpy memory (no copy)
            image.point_data.active_scalars_name = "rgb"
            tex = pv.Texture(image)
            tex.interpolate = False
            pl.add_mesh(quad, texture=tex, lighting=False, show_scalar_bar=False)
            self._pixels.append(pixels.reshape(self.panel_h, self.panel_w, 3))
            self._images.append(image)
            if n_panels > 1 or panel_labels[k]:
                pl.add_text(panel_labels[k], position=(x0 + 12, 10), font_size=max(8, h // 60), color="#bbbbbb")
            if k > 0:  # a thin divider between panels
                pl.add_mesh(pv.Line((x0, 0, 0.1), (x0, h, 0.1)), color="#444444", line_width=1)
        font = max(8, h // 45)
        self._time = pl.add_text("", position=(12, h - int(2.2 * font) - 6), font_size=font, color="white")
        self._bar_y = int(0.06 * h)
        self._bar_x1 = self.panel_w - 40
        self._bar_font = max(8, h // 60)
        self._bar = pv.Line((self._bar_x1 - 1, self._bar_y, 0.1), (self._bar_x1, self._bar_y, 0.1))
        pl.add_mesh(self._bar, color="white", line_width=3)
        self._bar_text = pl.add_text(
            "", position=(self._bar_x1 - 1, self._bar_y + 8), font_size=self._bar_font, color="white"
        )
        self._add_bars(bars, clim, bar_title, log)
        cam = pl.camera
        cam.parallel_projection = True
        cam.focal_point = (w / 2, h / 2, 0.0)
        cam.position = (w / 2, h / 2, 1000.0)
        cam.up = (0.0, 1.0, 0.0)
        cam.parallel_scale = h / 2
        cam.clipping_range = (1.0, 2000.0)

    def _add_bars(self, bars, clim, title, log) -> None:
        """One vertical colour bar per (label, 256x3 table), side by side, values beside the
        last; the labels (body names) below them in each table's middle colour."""
        from matplotlib.colors import ListedColormap

        w, h = self.size
        pl = self.plotter
        n = len(bars)
        left = w - self.bar_w + 10  # pixels
        bar_px = max(8, min(24, (self.bar_w // 3) // n))
        font = max(6, h // 80)
        line = int(2.0 * font)  # text line height in pixels (VTK's font size is in points)
        bottom, height = 0.18, 0.6  # the bars' place, fractions of the window height
        for k, (label, table) in enumerate(bars):
            dummy = pv.PolyData(np.array([[-10.0, -10.0, 0.0], [-11.0, -10.0, 0.0]]))
            dummy.point_data["v"] = np.array(clim, dtype=float)
            actor = pl.add_mesh(
                dummy, scalars="v", cmap=ListedColormap(table), clim=clim, log_scale=log, show_scalar_bar=False
            )
            pl.add_scalar_bar(
                title=" " * (k + 1),
                mapper=actor.mapper,
                vertical=True,
                position_x=(left + k * (bar_px + 3)) / w,
                position_y=bottom,
                width=bar_px / w * 1.6,
                height=height,
                n_labels=0,
                color="white",
            )
            if label:
                mid = tuple(int(255 * c) for c in table[170])
                pl.add_text(
                    label,
                    position=(left, int(bottom * h) - (k + 1) * line - 4),
                    font_size=font,
                    color="#%02x%02x%02x" % mid,
                )
        # value labels beside the last bar, at round values of the (log or linear) scale
        lo, hi = (np.log10(clim[0]), np.log10(clim[1])) if log else clim
        x = left + n * (bar_px + 3) + 4
        for value, text in bar_ticks(clim, log).items():
            frac = ((np.log10(value) if log else value) - lo) / (hi - lo)
            pl.add_text(
                f"- {text}", position=(x, int((bottom + frac * height) * h) - font), font_size=font, color="white"
            )
        pl.add_text(title, position=(left, int(0.8 * h) + 8), font_size=font, color="white")

    def draw(self, panels: list[np.ndarray], label: str, scale: tuple[int, str]) -> np.ndarray:
        """``panels``: (ny, nx, 3) uint8 images, row 0 at the bottom (a map's transpose, see
        MapMovie.colour); ``scale``: the scale bar's (length in pixels, label); returns the frame."""
        for pixels, image, rgb in zip(self._pixels, self._images, panels, strict=True):
            np.copyto(pixels, rgb)
            image.GetPointData().GetScalars().Modified()  # the texture re-reads it at the next render
        self._time.input = label
        length_px, text = scale
        self._bar.points[0, 0] = self._bar_x1 - length_px
        self._bar.Modified()
        self._bar_text.input = text
        text_px = int(0.9 * self._bar_font * len(text))  # about the label's width in pixels
        self._bar_text.position = (self._bar_x1 - max(length_px, text_px), self._bar_y + 8)
        self.plotter.render()
        return np.ascontiguousarray(self.plotter.screenshot(return_img=True)[..., :3])

    def close(self) -> None:
        self.plotter.close()
