"""The map style: SPH maps of every frame -> OUT/maps/*.hdf5, a movie and stills.

Two passes over the frames: the first reads and checks every frame and fixes what stays the
same for the whole movie (the field of view, the colour range); the second computes each
frame's maps (render/maps.py), writes them, colours them (render/map_view.py) and draws them
(render/map_scene.py). Nothing is written before every frame has been read.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from render.colors import RangeAccumulator
from render.errors import RenderError
from render.map_files import MapWriter, map_path
from render.map_view import (
    DENSITY_CMAP,
    MEAN_CMAP,
    SigmaRange,
    body_ramp,
    choose_field,
    cmap_table,
    collision_moments,
    colour_density,
    colour_image,
    log_level,
    read_diagnostics,
    scale_bar,
)
from render.maps import COARSEN_ABOVE, MapGrid, project, slice_density
from render.output import Frame, RunOutput
from render.units import TimeFormatter

PANEL_AXES = {"xy": "z", "xz": "y", "yz": "x"}  # panel name -> projection axis
PANEL_LABELS = {"xy": "face-on (x-y)", "xz": "edge-on (x-z)", "yz": "side (y-z)"}
MOMENT_LABELS = {"contact": "first contact", "max_separation": "maximum separation", "end": "end"}
RANGE_FRAMES = 40  # frames mapped to fix the colour range (evenly spaced)
CACHE_PARTICLES = 5_000_000  # keep frames in memory between the passes below this


def _frame_arrays(frame: Frame, path, need: list[str]) -> None:
    if len(frame) == 0 or not frame.names:
        raise RenderError(f"{path}: no particles or no point arrays (a truncated or damaged frame)")
    missing = [a for a in need if a not in frame.arrays]
    if missing:
        have = ", ".join(frame.names) or "none"
        raise RenderError(f"{path}: no such array {missing[0]!r} (arrays: {have})")
    n = len(frame)
    for a in need:
        if np.asarray(frame.arrays[a]).shape[0] != n:
            raise RenderError(f"{path}: array {a} has {np.asarray(frame.arrays[a]).shape[0]} values for {n} particles")
    if not np.all(np.isfinite(frame.points)):
        raise RenderError(f"{path}: non-finite particle positions")


class MapMovie:
    """Renders ``run`` in the map style with validated ``opts`` (see render/options.py)."""

    def __init__(self, run: RunOutput, opts, result):
        self.run, self.opts, self.result = run, opts, result
        frames = run.require_frames()
        idx = list(range(0, len(frames), opts.every))
        if idx[-1] != len(frames) - 1:
            idx.append(len(frames) - 1)
        self.indices = idx
        self.panels = opts.panels
        self.color_by = opts.color_by
        self.quantity = None if self.color_by in ("density", "body") else self.color_by
        self.need = (
            ["mass", "smoothing_length"]
            + (["body"] if self.color_by == "body" else [])
            + ([self.quantity] if self.quantity else [])
        )
        self.cache: dict[int, Frame] | None = {}

    # --- frames -----------------------------------------------------------------------------------
    def frame(self, i: int) -> Frame:
        if self.cache is not None and i in self.cache:
            return self.cache[i]
        f = self.run.read_frame(i, self.need)
        _frame_arrays(f, self.run.frames[i][1], self.need)
        keep = {a: np.asarray(f.arrays[a], dtype=np.float64) for a in self.need}
        f = Frame(f.time, f.points, keep)
        if self.cache is not None:
            self.cache[i] = f
            if sum(len(v) for v in self.cache.values()) > CACHE_PARTICLES:
                self.cache = None
        return f

    def maps(self, f: Frame, grid, n_bodies: int) -> np.ndarray:
        """A frame's maps on ``grid``, (nq, nx, ny): Sigma (or the slice density), then Sigma_b
        of every body but the last, then Sigma times the mean colour quantity."""
        m = f.arrays["mass"]
        cols = [m]
        if self.color_by == "body":  # the last body's share is what the others leave
            body = f.arrays["body"].astype(np.int64)
            cols += [m * (body == b) for b in range(n_bodies - 1)]
        if self.quantity:
            cols.append(m * f.arrays[self.quantity])
        if self.opts.map == "slice":
            return slice_density(
                f.points, m, f.arrays["smoothing_length"], grid, self.opts.slice_at, self.opts.device, columns=cols
            )
        return project(
            f.points,
            f.arrays["smoothing_length"],
            cols,
            grid,
            self.opts.device,
            None if self.opts.exact_maps else COARSEN_ABOVE,
        )

    def layers(self, out: np.ndarray, n_bodies: int) -> dict:
        """The map file's layers of maps ``out``: each body's mass fraction, the mean quantity."""
        main = out[0]
        layers = {}
        with np.errstate(invalid="ignore", divide="ignore"):
            if self.color_by == "body":
                rest = np.ones_like(main)
                for b in range(n_bodies - 1):
                    layers[f"mass_fraction_body{b}"] = np.where(main > 0, np.clip(out[1 + b] / main, 0.0, 1.0), np.nan)
                    rest -= np.nan_to_num(layers[f"mass_fraction_body{b}"], nan=0.0)
                layers[f"mass_fraction_body{n_bodies - 1}"] = np.where(main > 0, np.clip(rest, 0.0, 1.0), np.nan)
            if self.quantity:
                layers[f"mean_{self.quantity}"] = np.where(main > 0, out[-1] / main, np.nan)
        return layers

    # --- the whole movie ----------------------------------------------------------------------------
    def targets(self, want_movie: bool, want_stills: bool, movie_path, still_at: dict) -> list[Path]:
        out = [movie_path] if want_movie else []
        out += list(still_at.values())
        if self.opts.maps:
            out += [map_path(self.run.dir, i) for i in self.indices]
        return out

    def still_indices(self) -> dict[int, str]:
        """frame index -> still name; from --still-frames, else the collision's moments in
        diagnostics.csv, else the first, middle and last frame."""
        n = len(self.indices)
        if self.opts.still_frames is not None:
            out = {}
            for k in self.opts.still_frames:
                j = k + n if k < 0 else k
                if not 0 <= j < n:
                    raise RenderError(f"--still-frames: frame {k} is out of range (the movie has {n} frames)")
                out[self.indices[j]] = f"still_{self.indices[j]:05d}.png"
            return out
        csv_path = self.run.dir / "diagnostics.csv"
        moments = collision_moments(read_diagnostics(csv_path)) if csv_path.exists() else {}
        times = np.array([self.run.frames[i][0] for i in self.indices])
        out = {}
        if "contact" in moments:
            for name, t in moments.items():
                i = self.indices[int(np.argmin(np.abs(times - t)))]
                if i not in out:
                    out[i] = f"still_{i:05d}_{name}.png"
                    self.moments[i] = MOMENT_LABELS[name]
            return out
        for j in sorted({0, (n - 1) // 2, n - 1}):
            out[self.indices[j]] = f"still_{self.indices[j]:05d}.png"
        return out

    def render(self, want_movie: bool, want_stills: bool, movie_path, fmt) -> None:
        from render.map_scene import MapFrameDrawer, layout
        from render.movie import MovieWriter, partial_path, save_png
        from render.targets import check_targets

        from .progress import frame_bar

        opts, run, res = self.opts, self.run, self.result
        self.moments = {}
        still_names = self.still_indices() if want_stills else {}
        still_at = {i: run.dir / "stills" / name for i, name in still_names.items()}
        check_targets(
            run.dir,
            self.targets(want_movie, want_stills, movie_path, still_at),
            opts.overwrite,
            [partial_path(movie_path)] if want_movie else [],
        )

        # Pass 1: read every frame; the field of view and the colour range for the whole movie.
        n_bodies = 0
        for i in self.indices:
            f = self.frame(i)
            if self.color_by == "body":
                n_bodies = max(n_bodies, int(f.arrays["body"].max()) + 1)
        pw, ph, _ = layout(opts.size, len(self.panels))
        field = choose_field(
            (
                (self.frame(i).points, self.frame(i).arrays["mass"], self.frame(i).arrays["smoothing_length"])
                for i in self.indices
            ),
            tuple(PANEL_AXES[p] for p in self.panels),
            (pw, ph),
            follow=opts.camera_motion == "follow",
        )
        grids = dict(zip(self.indices, field.grids, strict=True))
        widest = field.largest[0]
        res.notes.append(
            f"{opts.camera_motion} camera, widest view {widest.x_edges[-1] - widest.x_edges[0]:.3g} x "
            f"{widest.y_edges[-1] - widest.y_edges[0]:.3g} {run.units.length}; "
            f"at least {100 * field.min_mass_in_view:.2f} % of the particles' mass in view in every frame"
        )
        sig = SigmaRange()
        qacc = RangeAccumulator(self.quantity, True) if self.quantity else None
        scan = sorted({self.indices[int(round(k))] for k in np.linspace(0, len(self.indices) - 1, RANGE_FRAMES)})
        for i in scan:
            f = self.frame(i)
            g = grids[i][0]  # the range needs no full resolution: half in each axis
            coarse = MapGrid(g.x_edges[::2], g.y_edges[::2], g.axis)
            sig.add(self.maps(f, coarse, n_bodies)[0])
            if qacc is not None:
                qacc.add(f.arrays[self.quantity])
        clim = opts.clim if (opts.clim is not None and self.quantity is None) else sig.clim()
        qclim = (opts.clim or qacc.result()) if qacc is not None else None

        units = run.units
        main_unit = units.unit_of("density" if opts.map == "slice" else "surface_density")
        main_name = "density in the slice" if opts.map == "slice" else "surface density"
        if self.color_by == "body":
            bars, title, bar_clim = (
                [(f"body {b}", body_ramp(b)) for b in range(n_bodies)],
                f"{main_name}\n[{main_unit}]",
                clim,
            )
        elif self.color_by == "density":
            table = cmap_table(opts.cmap or DENSITY_CMAP)
            bars, title, bar_clim = [("", table)], f"{main_name}\n[{main_unit}]", clim
        else:
            table = cmap_table(opts.cmap or MEAN_CMAP)
            bars, title, bar_clim = (
                [("", table)],
                "mass-weighted\n" + units.label(self.quantity).replace(" [", "\n["),
                qclim,
            )
        drawer = MapFrameDrawer(
            opts.size, len(self.panels), bars, bar_clim, title, [PANEL_LABELS[p] for p in self.panels]
        )
        timefmt = TimeFormatter(
            units.time, max(abs(run.frames[self.indices[0]][0]), abs(run.frames[self.indices[-1]][0]))
        )
        res.notes.append(f"colour {self.color_by}, {main_name} {clim[0]:.3g}..{clim[1]:.3g} {main_unit} (log)")

        # Pass 2: maps, colours, drawing.
        todo = self.indices if (want_movie or opts.maps) else sorted(still_at)
        writer = MapWriter() if opts.maps else None
        in_view = 1.0
        try:
            movie = MovieWriter(movie_path, opts.fps, opts.size, fmt) if want_movie else None
            bar = frame_bar(todo, opts.progress)
            with movie if movie is not None else contextlib.nullcontext():
                for i in bar:
                    f = self.frame(i)
                    images, panels = [], []
                    for grid in grids[i]:
                        out = self.maps(f, grid, n_bodies)
                        if writer is not None:  # float32 as stored: half the bytes to hand to the writer
                            panels.append(
                                (
                                    grid,
                                    out[0].astype(np.float32),
                                    {k: v.astype(np.float32) for k, v in self.layers(out, n_bodies).items()},
                                )
                            )
                        if opts.map == "surface_density":  # the map's integral: the mass in view
                            in_view = min(in_view, float(out[0].sum() * np.prod(grid.pixel) / f.arrays["mass"].sum()))
                        images.append(self.colour(out, clim, qclim, bars))
                    if writer is not None:
                        writer.submit(
                            map_path(run.dir, i),
                            f.time,
                            panels,
                            units,
                            run.frames[i][1].name,
                            opts.slice_at if opts.map == "slice" else None,
                        )
                    if movie is None and i not in still_at:
                        continue
                    label = timefmt(f.time)
                    scale = scale_bar(grids[i][0].pixel[0], pw, units.length)
                    frame_img = drawer.draw(images, label, scale)
                    if movie is not None:
                        movie.append(frame_img)
                    if i in still_at:
                        moment = self.moments.get(i)
                        img = drawer.draw(images, f"{label}   {moment}", scale) if moment else frame_img
                        save_png(still_at[i], img)
                        res.stills.append(still_at[i])
                if writer is not None:
                    writer.close()  # every map written before the movie is renamed into place
            bar.close()
        finally:
            drawer.close()
            if writer is not None:
                writer.close()
        if movie is not None:
            res.movie, res.movie_format, res.movie_frames = movie_path, fmt, movie.count
        if opts.map == "surface_density" and todo == self.indices:
            res.notes.append(f"the maps hold at least {100 * in_view:.2f} % of the mass in every frame")
        if opts.maps:
            res.maps = [map_path(run.dir, i) for i in self.indices]

    def colour(self, out, clim, qclim, bars) -> np.ndarray:
        """(ny, nx, 3) uint8 colours of a frame's maps ``out`` (see maps), row 0 at the bottom:
        the maps' transpose, the layout of the drawer's textures."""
        if self.quantity is None:
            return colour_image(
                out[: len(bars) if self.color_by == "body" else 1],
                clim,
                [t for _, t in bars],
                self.color_by == "body",
                self.opts.device,
            )
        # a mean: its own colour map, faded out where there is little mass
        main = out[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(main > 0, out[-1] / main, 0.0)
        rgb = colour_density(log_level(mean, qclim), bars[0][1])
        rgb = (rgb * np.clip(2.0 * log_level(main, clim), 0.0, 1.0)[..., None]).astype(np.uint8)
        return np.ascontiguousarray(rgb.transpose(1, 0, 2))
