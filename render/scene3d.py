"""Off-screen pyvista rendering of particle frames (no display needed: EGL or OSMesa).

One :class:`FrameRenderer` holds a plotter for a whole movie; each :meth:`FrameRenderer.render`
updates the particle positions, colours and radii in place and returns an RGB image.
"""

from __future__ import annotations

import ctypes.util
import glob
import math
import os

import numpy as np


def choose_gl_backend() -> str | None:
    """Pick VTK's off-screen window class when there is no display, before VTK makes one.

    VTK's Linux wheels choose X, EGL or OSMesa at run time; with no DISPLAY they still try X
    first (and warn). We name EGL (Debian: libegl1 + libegl-mesa0 + libgl1-mesa-dri) when its
    library and a vendor are installed, else OSMesa (libosmesa6). A forced class that fails
    falls back to VTK's own order. An explicit VTK_DEFAULT_OPENGL_WINDOW is left alone.
    """
    if os.environ.get("VTK_DEFAULT_OPENGL_WINDOW") or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return os.environ.get("VTK_DEFAULT_OPENGL_WINDOW")
    egl_vendor = glob.glob("/usr/share/glvnd/egl_vendor.d/*.json") + glob.glob("/etc/glvnd/egl_vendor.d/*.json")
    if ctypes.util.find_library("EGL") and egl_vendor:
        choice = "vtkEGLRenderWindow"
    elif ctypes.util.find_library("OSMesa"):
        choice = "vtkOSOpenGLRenderWindow"
    else:
        return None
    os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = choice
    return choice


choose_gl_backend()
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
import pyvista as pv  # noqa: E402

from render.colors import ColorScale  # noqa: E402
from render.framing import CameraSpec  # noqa: E402

pv.OFF_SCREEN = True

MODES = ("auto", "spheres", "points")
AUTO_POINTS_ABOVE = 50_000  # above this many particles 'auto' draws points (spheres are fill-bound on CPU)


def resolve_mode(mode: str, n_particles: int) -> str:
    if mode == "auto":
        return "points" if n_particles > AUTO_POINTS_ABOVE else "spheres"
    return mode


def _text_color(background) -> str:
    rgb = np.asarray(pv.Color(background).float_rgb)
    return "black" if rgb @ [0.299, 0.587, 0.114] > 0.5 else "white"


class FrameRenderer:
    """Renders frames of one movie with a fixed camera, colour scale and window size.

    mode: 'spheres' (world-space spheres of radius ``sphere_scale * smoothing_length``, drawn as
    shaded sphere splats) or 'points' (``point_size`` pixels, shaded); 'auto' picks by particle
    count. ``point_size=None`` sizes points from the median smoothing length on screen (1.5-4 px).
    """

    def __init__(
        self,
        size: tuple[int, int],
        camera: CameraSpec,
        scale: ColorScale,
        bar_title: str,
        *,
        mode: str = "auto",
        sphere_scale: float = 0.5,
        point_size: float | None = None,
        background: str = "black",
        anti_aliasing: bool = False,
    ):
        self.size = (int(size[0]), int(size[1]))
        self.camera = camera
        self.scale = scale
        self.bar_title = bar_title
        self.mode = mode
        self.sphere_scale = float(sphere_scale)
        self.point_size = point_size
        self.background = background
        self.text_color = _text_color(background)
        theme = pv.themes.DocumentTheme()
        # Multisampling multiplies the fragment work of a CPU rasteriser (llvmpipe): off by default.
        theme.multi_samples = 4 if anti_aliasing else 1
        self.plotter = pv.Plotter(off_screen=True, window_size=list(self.size), theme=theme)
        self.plotter.set_background(background)
        self._mesh: pv.PolyData | None = None
        self._actor = None
        self._bar_actor = None
        self._mode_used: str | None = None
        w, h = self.size
        self._text = self.plotter.add_text(
            "",
            position=(int(0.02 * w), int(h - 0.02 * w - 0.045 * h)),
            font_size=max(8, int(h / 40)),
            color=self.text_color,
        )

    # ------------------------------------------------------------------------------------------
    def _auto_point_size(self, radius: np.ndarray | None) -> float:
        if self.point_size is not None:
            return float(self.point_size)
        if radius is None or radius.size == 0:
            return 3.0
        r = float(np.median(radius)) * self.sphere_scale
        dist = math.dist(self.camera.position, self.camera.focal_point)
        visible = 2 * dist * math.tan(math.radians(self.camera.view_angle) / 2)
        # Capped at 4 px: many particles overlap in projection anyway, and a CPU rasteriser's
        # time grows with the pixels drawn (1e5 points: ~6 fps at 4 px, ~2 fps at 8 px).
        return float(np.clip(2 * r / visible * self.size[1], 1.5, 4.0))

    def _build(self, points: np.ndarray, colors: np.ndarray, radius: np.ndarray | None) -> None:
        pl = self.plotter
        if self._actor is not None:
            pl.remove_actor(self._actor, render=False)
        mesh = pv.PolyData(np.ascontiguousarray(points, dtype=np.float64))
        mesh.point_data["c"] = colors
        mode = resolve_mode(self.mode, mesh.n_points)
        if mode == "spheres" and radius is None:
            mode = "points"  # no smoothing lengths to size spheres by
        sc = self.scale
        bar = dict(
            title=self.bar_title.replace(" [", "\n["),
            vertical=True,
            position_x=0.84,
            position_y=0.08,
            height=0.7,
            width=0.035,
            color=self.text_color,
            title_font_size=max(10, self.size[1] // 40),
            label_font_size=max(9, self.size[1] // 48),
            fmt="%.3g",
            n_labels=5,
        )
        # The particles carry their colours (scale.rgb, the colour bar's own table); the bar is
        # drawn from a two-point mesh out of view with the same colour map, range and scale.
        # (Scalars mapped by VTK are not remapped for sphere splats when they change: pyvista
        # maps them once into a fixed colour array, so every later frame kept frame 0's colours.)
        bar_kwargs = dict(cmap=sc.cmap, clim=sc.clim, log_scale=sc.log, scalar_bar_args=bar, show_scalar_bar=True)
        if sc.categories:
            bar_kwargs.update(n_colors=len(sc.categories), annotations={float(k): v for k, v in sc.categories.items()})
            bar.update(n_labels=0)
        if self._bar_actor is None:
            far = np.asarray(self.camera.position) * 10.0 + 1.0
            dummy = pv.PolyData(np.array([far, far * 1.01]))
            dummy.point_data["v"] = np.array(sc.clim, dtype=np.float64)
            self._bar_actor = pl.add_mesh(dummy, scalars="v", opacity=0.0, **bar_kwargs)
        kwargs = dict(scalars="c", rgb=True, show_scalar_bar=False)
        if mode == "spheres":
            mesh.point_data["r"] = radius
            actor = pl.add_mesh(mesh, style="points_gaussian", render_points_as_spheres=True, emissive=False, **kwargs)
            actor.mapper.scale_array = "r"
            actor.mapper.scale_factor = self.sphere_scale
        else:
            actor = pl.add_mesh(
                mesh, style="points", render_points_as_spheres=True, point_size=self._auto_point_size(radius), **kwargs
            )
        self._mesh, self._actor, self._mode_used = mesh, actor, mode
        for bar_actor in pl.scalar_bars.values():  # keep the title clear of the top label
            bar_actor.SetVerticalTitleSeparation(max(6, self.size[1] // 60))
        pl.camera_position = self.camera.as_pyvista()
        pl.camera.view_angle = self.camera.view_angle
        pl.camera.clipping_range = self._clipping_range()

    def _clipping_range(self) -> tuple[float, float]:
        dist = math.dist(self.camera.position, self.camera.focal_point)
        return (max(dist * 1e-3, 1e-300), dist * 1e3)

    @property
    def mode_used(self) -> str | None:
        """'spheres' or 'points' once the first frame is drawn."""
        return self._mode_used

    def render(self, points: np.ndarray, values: np.ndarray, radius: np.ndarray | None, label: str) -> np.ndarray:
        """Draw one frame and return it as an (height, width, 3) uint8 array."""
        colors = self.scale.rgb(values)
        radius = None if radius is None else np.asarray(radius, dtype=np.float64)
        mesh = self._mesh
        if mesh is None or mesh.n_points != len(points):
            self._build(points, colors, radius)
        else:
            mesh.points[:] = points
            mesh.point_data["c"][:] = colors
            if self._mode_used == "spheres":
                mesh.point_data["r"][:] = radius
            for name in ("c", "r"):  # VTK re-reads an array only when the array is marked
                arr = mesh.GetPointData().GetArray(name)
                if arr is not None:
                    arr.Modified()
            mesh.Modified()
        self._text.input = label
        self.plotter.render()
        img = self.plotter.screenshot(return_img=True)
        return np.ascontiguousarray(img[..., :3])

    def close(self) -> None:
        self.plotter.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
