"""Render options: defaults, the scene's ``render`` section, and validation.

Precedence, key by key: built-in defaults < the ``render`` section of OUT/scene.yaml < flags.
Only one of movie / stills asked for (true): the other is off; neither: both are made.
The simulator's scene schema (warpsph/config/scene.py) has movie, stills, color_by, size, fps; the
other keys are accepted here for hand-written sections (``enabled`` is ignored).

Scene section (all keys optional)::

    render:
      movie: true              # true / false, or a file name relative to the output folder
      stills: true             # first, middle and last frame as PNG in OUT/stills/
      still_frames: [0, -1]    # frame indices instead (negative counts from the end)
      style: auto              # maps | particles | volume (auto: particles when a particle-only
                               #   key below is given, else maps)
      panels: xy               # maps: xy (face-on), or xy,xz (face-on and edge-on side by side)
      map: surface_density     # maps: surface_density (line-of-sight projection) | slice
      slice_at: 0.0            # maps: the slice's position along the line of sight
      maps: true               # maps: also write OUT/maps/map_NNNNN.hdf5
      exact_maps: false        # maps: every particle at every pixel (default: particles wider
                               #   than 32 pixels on coarser levels, <= 1.1 % of their peak)
      camera_motion: follow    # maps: follow (moves and zooms smoothly with the bodies) | fixed
      device: cpu              # Warp device for the maps (cpu, cuda:0)
      color_by: density        # density | internal_energy | pressure | body (maps default: body
                               #   when the frames have bodies, else density)
      size: 1280x720           # or [1280, 720]
      fps: 24
      mode: auto               # auto | spheres | points
      view: auto               # auto | top | front | side | oblique
      zoom: 1.0
      every: 1                 # use every n-th frame
      clim: [1.0e2, 2.0e4]     # fixed colour range instead of the automatic one
      cmap: plasma
      background: black
      sphere_scale: 0.5        # sphere radius / smoothing length
      point_size: null         # pixels in points mode (null: from the smoothing length)
      camera: {position: [x, y, z], focal_point: [x, y, z], view_up: [0, 0, 1]}
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from render.colors import COLOR_BY_CHOICES
from render.errors import RenderError
from render.framing import VIEW_CHOICES

MODE_CHOICES = ("auto", "spheres", "points")
STYLE_CHOICES = ("auto", "maps", "particles", "volume")
MAP_CHOICES = ("surface_density", "slice")
PANEL_CHOICES = ("xy", "xz", "yz")
# Options that only the particle style uses: naming one (with style auto) picks that style.
PARTICLE_ONLY = {
    "mode",
    "view",
    "zoom",
    "camera_position",
    "focal_point",
    "view_up",
    "sphere_scale",
    "point_size",
    "anti_aliasing",
    "background",
    "camera",
}


@dataclass
class RenderOptions:
    movie: Path | None = None  # None: default OUT/movie.mp4 when a movie is made
    make_movie: bool | None = None  # None: decided from what was asked (both when nothing was)
    stills: bool | None = None
    still_frames: list[int] | None = None
    style: str = "auto"
    panels: tuple[str, ...] = ("xy",)
    map: str = "surface_density"
    slice_at: float = 0.0
    maps: bool = True
    exact_maps: bool = False  # maps: no coarser levels (render.maps.project)
    camera_motion: str = "follow"  # maps: follow (moves and zooms smoothly) | fixed
    device: str = "cpu"
    color_by: str | None = None  # None: body for maps of runs with bodies, else density
    size: tuple[int, int] = (1280, 720)
    fps: float = 24.0
    mode: str = "auto"
    view: str = "auto"
    zoom: float = 1.0
    every: int = 1
    clim: tuple[float, float] | None = None
    log: bool | None = None
    cmap: str | None = None
    background: str = "black"
    sphere_scale: float = 0.5
    point_size: float | None = None
    camera_position: tuple[float, float, float] | None = None
    focal_point: tuple[float, float, float] | None = None
    view_up: tuple[float, float, float] | None = None
    anti_aliasing: bool = False
    overwrite: bool = False
    progress: bool = True
    extra: dict = field(default_factory=dict)

    def updated(self, **changes) -> RenderOptions:
        return replace(self, **{k: v for k, v in changes.items() if v is not None})


def parse_size(text) -> tuple[int, int]:
    if isinstance(text, (list, tuple)) and len(text) == 2:
        w, h = text
    else:
        parts = str(text).lower().replace(" ", "").split("x")
        if len(parts) != 2:
            raise RenderError(f"--size must be WIDTHxHEIGHT (e.g. 1280x720), got {text!r}")
        w, h = parts
    try:
        w, h = int(w), int(h)
    except (TypeError, ValueError):
        raise RenderError(f"--size must be WIDTHxHEIGHT in whole pixels, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise RenderError(f"--size {w}x{h}: width and height must be 16..8192 pixels")
    return w, h


def parse_vector(text, name: str, n: int = 3) -> tuple[float, ...]:
    if isinstance(text, (list, tuple)):
        parts = list(text)
    else:
        parts = [p for p in str(text).replace(" ", "").split(",") if p != ""]
    try:
        vals = tuple(float(p) for p in parts)
    except (TypeError, ValueError):
        raise RenderError(f"{name} must be {n} comma-separated numbers, got {text!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise RenderError(f"{name} must be {n} finite comma-separated numbers, got {text!r}")
    return vals


def parse_frames(text, name: str = "--still-frames") -> list[int]:
    parts = list(text) if isinstance(text, (list, tuple)) else [p for p in str(text).split(",") if p.strip()]
    try:
        out = [int(p) for p in parts]
    except (TypeError, ValueError):
        raise RenderError(f"{name} must be comma-separated frame indices, got {text!r}") from None
    if not out:
        raise RenderError(f"{name}: no frame index given")
    return out


def _positive(value, name: str, integer: bool = False):
    try:
        v = int(value) if integer else float(value)
    except (TypeError, ValueError):
        raise RenderError(f"{name} must be a positive number, got {value!r}") from None
    if integer and float(value) != v:
        raise RenderError(f"{name} must be a whole number, got {value!r}")
    if not (math.isfinite(v) and v > 0):
        raise RenderError(f"{name} must be positive, got {value!r}")
    return v


def check_choice(value, choices, name: str) -> str:
    if value not in choices:
        raise RenderError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return value


def parse_panels(text) -> tuple[str, ...]:
    parts = list(text) if isinstance(text, (list, tuple)) else [p.strip() for p in str(text).split(",") if p.strip()]
    bad = [p for p in parts if p not in PANEL_CHOICES]
    if not parts or bad or len(set(parts)) != len(parts) or len(parts) > 2:
        raise RenderError(
            f"--panels must be one or two of {', '.join(PANEL_CHOICES)} separated by a comma, got {text!r}"
        )
    return tuple(parts)


def validate(opts: RenderOptions) -> RenderOptions:
    if opts.color_by is not None:
        check_choice(opts.color_by, COLOR_BY_CHOICES, "--color-by")
    check_choice(opts.style, STYLE_CHOICES, "--style")
    check_choice(opts.map, MAP_CHOICES, "--map")
    check_choice(opts.camera_motion, ("follow", "fixed"), "--camera-motion")
    if not isinstance(opts.exact_maps, bool):
        raise RenderError(f"exact_maps must be true or false, got {opts.exact_maps!r}")
    opts.panels = parse_panels(opts.panels)
    try:
        opts.slice_at = float(opts.slice_at)
    except (TypeError, ValueError):
        raise RenderError(
            f"--slice-at must be a number (a position along the line of sight), got {opts.slice_at!r}"
        ) from None
    if not math.isfinite(opts.slice_at):
        raise RenderError(f"--slice-at must be finite, got {opts.slice_at!r}")
    if not re.fullmatch(r"cpu|cuda(:\d+)?", str(opts.device)):
        raise RenderError(f"--device must be cpu or cuda[:N], got {opts.device!r}")
    check_choice(opts.mode, MODE_CHOICES, "--mode")
    check_choice(opts.view, VIEW_CHOICES, "--view")
    opts.size = parse_size(opts.size)
    opts.fps = _positive(opts.fps, "--fps")
    opts.zoom = _positive(opts.zoom, "--zoom")
    opts.every = _positive(opts.every, "--every", integer=True)
    opts.sphere_scale = _positive(opts.sphere_scale, "--sphere-scale")
    if opts.point_size is not None:
        opts.point_size = _positive(opts.point_size, "--point-size")
    if opts.clim is not None:
        lo, hi = parse_vector(opts.clim, "--clim", 2)
        if not lo < hi:
            raise RenderError(f"--clim must be LO,HI with LO < HI, got {lo},{hi}")
        opts.clim = (lo, hi)
    for name in ("camera_position", "focal_point", "view_up"):
        v = getattr(opts, name)
        if v is not None:
            setattr(opts, name, parse_vector(v, "--" + name.replace("_", "-")))
    if (opts.focal_point is not None or opts.view_up is not None) and opts.camera_position is None:
        raise RenderError("--focal-point and --view-up need --camera-position as well")
    if opts.still_frames is not None:
        opts.still_frames = parse_frames(opts.still_frames)
    if opts.movie is not None:
        opts.movie = Path(opts.movie)
        if opts.movie.suffix.lower() not in (".mp4", ".gif"):
            raise RenderError(f"--movie must name an .mp4 or .gif file, got {str(opts.movie)!r}")
    return opts


_SCENE_KEYS = {
    "enabled",
    "style",
    "panels",
    "map",
    "slice_at",
    "maps",
    "exact_maps",
    "device",
    "camera_motion",
    "movie",
    "stills",
    "still_frames",
    "color_by",
    "size",
    "fps",
    "mode",
    "view",
    "zoom",
    "every",
    "clim",
    "cmap",
    "background",
    "sphere_scale",
    "point_size",
    "camera",
    "log",
    "anti_aliasing",
}


def from_scene(section, out_dir: Path) -> dict:
    """Option changes from a scene's ``render`` section (validated later with the rest)."""
    if section is None:
        return {}
    if not isinstance(section, dict):
        raise RenderError("scene.yaml: render must be a mapping")
    unknown = sorted(set(section) - _SCENE_KEYS)
    if unknown:
        raise RenderError(
            f"scene.yaml: render.{unknown[0]} is not a render option (allowed: {', '.join(sorted(_SCENE_KEYS))})"
        )
    out: dict = {}
    for key, value in section.items():
        if key == "enabled" or value is None:
            continue
        if key == "movie":
            if value is False:
                out["make_movie"] = False
            elif value is True:
                out["make_movie"] = True
            else:
                p = Path(str(value))
                out["movie"] = p if p.is_absolute() else out_dir / p
                out["make_movie"] = True
        elif key == "camera":
            if not isinstance(value, dict):
                raise RenderError("scene.yaml: render.camera must be a mapping with position, focal_point, view_up")
            bad = sorted(set(value) - {"position", "focal_point", "view_up"})
            if bad:
                raise RenderError(f"scene.yaml: render.camera.{bad[0]} is not allowed (position, focal_point, view_up)")
            for k, dest in (("position", "camera_position"), ("focal_point", "focal_point"), ("view_up", "view_up")):
                if value.get(k) is not None:
                    out[dest] = value[k]
        else:
            out[key] = value
    return out


OPTION_NAMES = {f.name for f in fields(RenderOptions)}
