"""Camera placement: a fixed camera that keeps the particles of a whole run in view.

The extent is the union over frames of each frame's robust box (the 0.5-99.5 percentile range
of every coordinate), so a few far ejecta do not shrink the bodies to dots. The camera distance
is the smallest one at which all eight corners of that box fit the view, plus a margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from render.errors import RenderError

# Unit vectors from the focal point towards the camera, and the screen's up direction.
VIEWS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),  # looking down -z: the x-y plane
    "front": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),  # looking along +y: the x-z plane
    "side": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),  # looking along -x: the y-z plane
    "oblique": ((0.0, -math.cos(math.radians(35)), math.sin(math.radians(35))), (0.0, 0.0, 1.0)),
}
VIEW_CHOICES = ("auto", *VIEWS)


@dataclass(frozen=True)
class CameraSpec:
    """A pyvista camera: position, focal point, view up (world coordinates), vertical view angle."""

    position: tuple[float, float, float]
    focal_point: tuple[float, float, float]
    view_up: tuple[float, float, float]
    view_angle: float = 30.0

    def as_pyvista(self) -> list[tuple[float, float, float]]:
        return [self.position, self.focal_point, self.view_up]


def robust_box(points: np.ndarray, percentile: float = 0.5) -> np.ndarray:
    """(2, 3) array [lower, upper] of the ``percentile``..``100-percentile`` range per axis."""
    pts = np.asarray(points, dtype=np.float64)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.shape[0] == 0:
        return np.array([[np.inf] * 3, [-np.inf] * 3])
    if pts.shape[0] < 200:  # too few for percentiles to mean anything
        return np.stack([pts.min(axis=0), pts.max(axis=0)])
    return np.percentile(pts, [percentile, 100.0 - percentile], axis=0)


def union_box(boxes) -> np.ndarray:
    boxes = [b for b in boxes if np.all(np.isfinite(b))]
    if not boxes:
        raise RenderError("no finite particle positions in any frame")
    stack = np.stack(boxes)
    return np.stack([stack[:, 0].min(axis=0), stack[:, 1].max(axis=0)])


def is_flat(box: np.ndarray, axis: int = 2, rel: float = 1e-6) -> bool:
    """True when the box has (almost) no extent along ``axis`` (a 2-D or 1-D run)."""
    ext = box[1] - box[0]
    return bool(ext[axis] <= rel * max(float(ext.max()), 1e-300))


def _normalize(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n == 0:
        raise RenderError(f"camera direction {tuple(v)} has zero length")
    return v / n


def fit_camera(
    box: np.ndarray,
    size: tuple[int, int],
    view: str = "auto",
    *,
    zoom: float = 1.0,
    margin: float = 1.08,
    view_angle: float = 30.0,
    region: tuple[float, float, float, float] = (0.0, 1.0, 0.0, 1.0),
) -> CameraSpec:
    """Camera looking at the centre of ``box`` from direction ``view``, distance fitted to the box.

    ``view='auto'`` looks down on the x-y plane for flat (2-D) extents, otherwise obliquely
    (35 degrees above the x-y plane, looking along +y). ``zoom > 1`` moves closer.
    ``region`` = (left, right, bottom, top) fractions of the image the box is fitted into (the
    rest is left to the colour bar and the time label).
    """
    if view not in VIEW_CHOICES:
        raise RenderError(f"--view must be one of {', '.join(VIEW_CHOICES)}, got {view!r}")
    if not zoom > 0:
        raise RenderError(f"--zoom must be positive, got {zoom}")
    box = np.asarray(box, dtype=np.float64)
    if view == "auto":
        view = "top" if is_flat(box) else "oblique"
    to_camera, up = VIEWS[view]
    back = _normalize(to_camera)  # focal point -> camera
    fwd = -back
    right = _normalize(np.cross(fwd, up))
    upv = np.cross(right, fwd)
    centre = 0.5 * (box[0] + box[1])
    ext = box[1] - box[0]
    scale = float(max(ext.max(), 1e-300))
    if not np.isfinite(scale):
        raise RenderError("particle extent is not finite")
    # Pad a degenerate box (a single point, or a flat one seen edge-on) so something is framed.
    half = np.maximum(0.5 * ext, 0.02 * scale if scale > 1e-300 else 1.0)
    width, height = size
    x0, x1, y0, y1 = region
    tan_v_full = math.tan(math.radians(view_angle) / 2)
    tan_h_full = tan_v_full * width / height
    tan_h = tan_h_full * (x1 - x0)
    tan_v = tan_v_full * (y1 - y0)
    dist = 0.0
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                d = np.array([sx, sy, sz]) * half
                depth_off = float(d @ fwd)
                dist = max(dist, abs(float(d @ right)) / tan_h - depth_off, abs(float(d @ upv)) / tan_v - depth_off)
    dist = max(dist, float(np.linalg.norm(half)) * 1.01) * margin / zoom  # stay outside the box
    # Shift camera and focal point so the box centre lands in the middle of ``region``.
    shift = -((x0 + x1) - 1.0) * dist * tan_h_full * right - ((y0 + y1) - 1.0) * dist * tan_v_full * upv
    focal = centre + shift
    pos = focal + back * dist
    return CameraSpec(tuple(map(float, pos)), tuple(map(float, focal)), tuple(map(float, upv)), view_angle)
