"""Library entry points: render a run's output folder to a movie, stills or the 1-D figure.

    from render import render_run
    result = render_run("out/collision", color_by="body", size=(1280, 720))

For 3-D (and 2-D) runs this makes a movie and/or stills from the frames; for 1-D runs the
four-panel profile figure (OUT/profiles.png). Existing files are never replaced unless
``overwrite=True``. Bad input raises :class:`render.errors.RenderError`.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from render.colors import LOG_QUANTITIES, RangeAccumulator, make_scale
from render.errors import RenderError
from render.framing import CameraSpec, fit_camera, robust_box, union_box
from render.options import OPTION_NAMES, PARTICLE_ONLY, RenderOptions, from_scene, validate
from render.output import Frame, RunOutput
from render.targets import check_targets
from render.units import TimeFormatter

MAX_SCAN_FRAMES = 100  # frames read to fix the colour range and extent (evenly spaced)
CACHE_PARTICLE_FRAMES = 5_000_000  # keep frames in memory between scan and render below this
FIT_REGION = (0.03, 0.82, 0.04, 0.90)  # image part the particles are framed in (bar right, time top)


@dataclass
class RenderResult:
    movie: Path | None = None
    movie_format: str | None = None
    movie_frames: int = 0
    stills: list[Path] = field(default_factory=list)
    maps: list[Path] = field(default_factory=list)
    profiles: Path | None = None
    figure: object | None = None  # the matplotlib Figure of a 1-D run
    notes: list[str] = field(default_factory=list)

    @property
    def written(self) -> list[Path]:
        return [p for p in (self.movie, *self.stills, self.profiles) if p is not None]


def build_options(out_dir, scene_section=None, **changes) -> RenderOptions:
    """Defaults, then the scene's render section, then ``changes``; validated."""
    unknown = sorted(set(changes) - OPTION_NAMES)
    if unknown:
        raise TypeError(f"unknown render option {unknown[0]!r}")
    scene_changes = from_scene(scene_section, Path(out_dir))
    asked = {k for k in ("movie", "make_movie", "stills", "still_frames") if changes.get(k) is not None}
    if asked and changes.get("maps") is None:
        changes = {**changes, "maps": False}  # a movie or stills asked for by name: no map files unless named too
    elif changes.get("maps") and not asked:
        changes = {**changes, "make_movie": False, "stills": False}  # only the maps asked for
    opts = RenderOptions().updated(**scene_changes).updated(**changes)
    if opts.style == "auto":
        named = {k for k, v in {**scene_changes, **changes}.items() if v is not None}
        opts.style = "particles" if named & PARTICLE_ONLY else "maps"
    return validate(opts)


def render_run(out_dir, options: RenderOptions | None = None, **changes) -> RenderResult:
    """Render ``out_dir`` with ``options`` (or defaults < scene render section < ``changes``)."""
    run = out_dir if isinstance(out_dir, RunOutput) else RunOutput(out_dir)
    if options is None:
        options = build_options(run.dir, run.scene.get("render"), **changes)
    elif changes:
        options = validate(options.updated(**changes))
    if run.dimension == 1:
        from render.profiles import profiles_figure

        path, fig = profiles_figure(run, overwrite=options.overwrite)
        notes = (
            ["1-D run: made the profile figure (no movie or stills)"] if (options.make_movie or options.stills) else []
        )
        return RenderResult(profiles=path, figure=fig, notes=notes)
    if options.style == "auto":
        options = options.updated(style="maps")
    if options.color_by is None:
        has_body = options.style == "maps" and "body" in run.read_frame(0, ("body",)).arrays
        options = options.updated(color_by="body" if has_body else "density")
    if options.style == "particles":
        return render_3d(run, options)
    return render_maps(run, options)


def _movie_target(run: RunOutput, opts: RenderOptions, result: RenderResult):
    """(path, format) of the movie to write: MP4, or GIF where MP4 is unavailable."""
    from render.movie import resolve_movie_path

    requested = opts.movie if opts.movie is not None else run.dir / "movie.mp4"
    movie_path, fmt = resolve_movie_path(requested)
    if fmt == "mp4" and (opts.size[0] % 2 or opts.size[1] % 2):
        raise RenderError(f"--size {opts.size[0]}x{opts.size[1]}: MP4 needs an even width and height")
    if movie_path != requested:
        result.notes.append(f"MP4 unavailable; writing a GIF instead: {movie_path}")
    return movie_path, fmt


def render_maps(run: RunOutput, opts: RenderOptions) -> RenderResult:
    """Map style (and the volume look): SPH maps, a movie, stills; see render/map_movie.py."""
    from render.map_movie import MapMovie

    want_movie, want_stills = _wanted(opts)
    if not (want_movie or want_stills or opts.maps):
        raise RenderError("nothing to render: the movie, the stills and the maps are all switched off")
    result = RenderResult()
    movie_path, fmt = _movie_target(run, opts, result) if want_movie else (None, None)
    if opts.style == "volume":
        from render.volume import VolumeMovie

        VolumeMovie(run, opts, result).render(want_movie, want_stills, movie_path, fmt)
    else:
        MapMovie(run, opts, result).render(want_movie, want_stills, movie_path, fmt)
    return result


# ----------------------------------------------------------------------------------------------
def _wanted(opts: RenderOptions) -> tuple[bool, bool]:
    movie = opts.make_movie if opts.make_movie is not None else (opts.stills is not True)
    stills = opts.stills if opts.stills is not None else (opts.make_movie is not True)
    if opts.still_frames is not None and opts.stills is None:
        stills = True
    return bool(movie), bool(stills)


def _still_indices(opts: RenderOptions, n: int) -> list[int]:
    if opts.still_frames is None:
        return sorted({0, (n - 1) // 2, n - 1})
    out = []
    for i in opts.still_frames:
        j = i + n if i < 0 else i
        if not 0 <= j < n:
            raise RenderError(f"--still-frames: frame {i} is out of range (the movie has {n} frames)")
        out.append(j)
    return sorted(set(out))


class _FrameSource:
    """Reads frames (with a small cache), keeping only what rendering needs."""

    def __init__(self, run: RunOutput, indices: list[int], quantity: str):
        self.run = run
        self.indices = indices
        self.quantity = quantity
        self.cache: dict[int, Frame] | None = {}

    def get(self, i: int) -> Frame:
        if self.cache is not None and i in self.cache:
            return self.cache[i]
        f = self.run.read_frame(i, (self.quantity, "smoothing_length"))
        path = self.run.frames[i][1]
        if len(f) == 0 or not f.names:
            raise RenderError(f"{path}: no particles or no point arrays (a truncated or damaged frame)")
        if self.quantity not in f.arrays:
            have = ", ".join(f.names)
            raise RenderError(f"{path}: --color-by {self.quantity}: no such array (arrays: {have})")
        keep = {self.quantity: f.arrays[self.quantity]}
        if "smoothing_length" in f.arrays:
            keep["smoothing_length"] = f.arrays["smoothing_length"]
        f = Frame(f.time, f.points, keep)
        if self.cache is not None:
            self.cache[i] = f
            if sum(len(v) for v in self.cache.values()) > CACHE_PARTICLE_FRAMES:
                self.cache = None
        return f


def render_3d(run: RunOutput, opts: RenderOptions) -> RenderResult:
    from render.movie import MovieWriter, partial_path, save_png
    from render.scene3d import FrameRenderer  # first: picks the off-screen GL backend before VTK starts

    frames = run.require_frames()
    indices = list(range(0, len(frames), opts.every))
    if indices[-1] != len(frames) - 1:
        indices.append(len(frames) - 1)  # always end on the last frame
    want_movie, want_stills = _wanted(opts)
    if not (want_movie or want_stills):
        raise RenderError("nothing to render: both the movie and the stills are switched off")
    result = RenderResult()

    # Targets first: refuse before any work if something would be overwritten.
    movie_path, fmt = _movie_target(run, opts, result) if want_movie else (None, None)
    still_pos = _still_indices(opts, len(indices)) if want_stills else []
    still_paths = {p: run.dir / "stills" / f"still_{indices[p]:05d}.png" for p in still_pos}
    targets = ([movie_path] if movie_path else []) + list(still_paths.values())
    check_targets(run.dir, targets, opts.overwrite, [partial_path(movie_path)] if movie_path else [])

    # Scan: one colour range and one camera for the whole movie.
    quantity = opts.color_by
    log = (quantity in LOG_QUANTITIES) if opts.log is None else opts.log
    source = _FrameSource(run, indices, quantity)
    scan = (
        indices
        if len(indices) <= MAX_SCAN_FRAMES
        else sorted({indices[int(round(k))] for k in np.linspace(0, len(indices) - 1, MAX_SCAN_FRAMES)})
    )
    acc = RangeAccumulator(quantity, log)
    boxes = []
    h_med = None
    for i in scan:
        f = source.get(i)
        if h_med is None and "smoothing_length" in f.arrays and len(f):
            h_med = float(np.nanmedian(f.arrays["smoothing_length"]))
        if quantity != "body" and opts.clim is None:
            acc.add(f.arrays[quantity])
        boxes.append(robust_box(f.points))
    scale = make_scale(quantity, opts.clim, opts.cmap, opts.log, acc)
    if opts.camera_position is not None:
        box = union_box(boxes)
        focal = opts.focal_point or tuple(0.5 * (box[0] + box[1]))
        camera = CameraSpec(opts.camera_position, tuple(map(float, focal)), opts.view_up or (0.0, 0.0, 1.0))
    else:
        box = union_box(boxes)
        if h_med is not None and np.isfinite(h_med):  # spheres reach beyond the particle centres
            box = box + np.array([[-1.0], [1.0]]) * opts.sphere_scale * h_med
        camera = fit_camera(box, opts.size, opts.view, zoom=opts.zoom, region=FIT_REGION)
    units = run.units
    timefmt = TimeFormatter(units.time, max(abs(frames[indices[0]][0]), abs(frames[indices[-1]][0])))
    bar_title = "body" if quantity == "body" else units.label(quantity)

    todo = indices if want_movie else [indices[p] for p in still_pos]
    still_at = {indices[p]: path for p, path in still_paths.items()}
    from .progress import frame_bar

    renderer = FrameRenderer(
        opts.size,
        camera,
        scale,
        bar_title,
        mode=opts.mode,
        sphere_scale=opts.sphere_scale,
        point_size=opts.point_size,
        background=opts.background,
        anti_aliasing=opts.anti_aliasing,
    )
    try:
        movie = MovieWriter(movie_path, opts.fps, opts.size, fmt) if want_movie else None
        bar = frame_bar(todo, opts.progress)
        with movie if movie is not None else contextlib.nullcontext():
            for i in bar:
                f = source.get(i)
                img = renderer.render(f.points, f.arrays[quantity], f.arrays.get("smoothing_length"), timefmt(f.time))
                if movie is not None:
                    movie.append(img)
                if i in still_at:
                    save_png(still_at[i], img)
                    result.stills.append(still_at[i])
        bar.close()
    finally:
        renderer.close()
    if movie is not None:
        result.movie, result.movie_format, result.movie_frames = movie_path, fmt, movie.count
    result.notes.append(
        f"mode {renderer.mode_used}, colour {quantity} {scale.clim[0]:.3g}..{scale.clim[1]:.3g}"
        f"{' (log)' if scale.log else ''}"
    )
    return result
