"""The 3-D look (``--style volume``): a volume rendering of the SPH density on a voxel grid.

Each frame's density rho(r) = sum_j m_j W_3(|r - r_j|, h_j) is put on a VOXELS^3 grid (render/
maps.py density_grid, a Warp kernel) over a cube that holds MASS_IN_VIEW of the frame's mass and
follows the bodies as the map style's view does; pyvista ray-casts log10 rho with an opacity
that rises with density, seen obliquely. Stills as in the map style.
"""

from __future__ import annotations

import contextlib

import numpy as np

from render.framing import fit_camera
from render.map_movie import MapMovie
from render.map_view import DENSITY_CMAP, choose_field
from render.map_view import length_text as scale_text
from render.maps import density_grid
from render.units import TimeFormatter

VOXELS = 96  # voxels along each edge of the cube
DECADES = 5.0  # log10 rho range shown below the densest voxel of the run


class VolumeMovie(MapMovie):
    """Renders ``run`` as volume renderings (reuses the map style's frame reading and stills)."""

    def render(self, want_movie: bool, want_stills: bool, movie_path, fmt) -> None:
        from render.movie import MovieWriter, partial_path, save_png
        from render.scene3d import pv
        from render.targets import check_targets

        from .progress import frame_bar

        opts, run, res = self.opts, self.run, self.result
        self.moments = {}
        still_at = {i: run.dir / "stills" / n for i, n in (self.still_indices() if want_stills else {}).items()}
        check_targets(
            run.dir,
            ([movie_path] if want_movie else []) + list(still_at.values()),
            opts.overwrite,
            [partial_path(movie_path)] if want_movie else [],
        )
        # a cube per frame that follows the bodies: the map style's smooth view in x-y and x-z
        field = choose_field(
            (
                (self.frame(i).points, self.frame(i).arrays["mass"], self.frame(i).arrays["smoothing_length"])
                for i in self.indices
            ),
            ("z", "y"),
            (VOXELS, VOXELS),
            follow=opts.camera_motion == "follow",
        )
        cubes = {}
        for i, (xy, xz) in zip(self.indices, field.grids, strict=True):
            edge = xy.x_edges[-1] - xy.x_edges[0]
            centre = np.array(
                [
                    0.5 * (xy.x_edges[0] + xy.x_edges[-1]),
                    0.5 * (xy.y_edges[0] + xy.y_edges[-1]),
                    0.5 * (xz.y_edges[0] + xz.y_edges[-1]),
                ]
            )
            cubes[i] = (centre - 0.5 * edge, edge / VOXELS)

        def grid_of(i):
            f = self.frame(i)
            origin, spacing = cubes[i]
            rho = density_grid(
                f.points, f.arrays["mass"], f.arrays["smoothing_length"], origin, spacing, (VOXELS,) * 3, opts.device
            )
            return np.log10(np.maximum(rho, 1e-300))

        top = max(float(grid_of(i).max()) for i in self.indices[:: max(1, len(self.indices) // 20)])
        clim = (top - DECADES, top)
        image = pv.ImageData(dimensions=(VOXELS,) * 3, spacing=(1.0,) * 3)  # voxel units; the camera scales
        image.point_data["log_density"] = np.full(VOXELS**3, clim[0], dtype=np.float32)
        pl = pv.Plotter(off_screen=True, window_size=list(opts.size))
        pl.set_background("black")
        units = run.units
        pl.add_volume(
            image,
            scalars="log_density",
            cmap=opts.cmap or DENSITY_CMAP,
            clim=clim,
            opacity=[0.0, 0.03, 0.15, 0.45, 0.9],
            shade=False,
            scalar_bar_args=dict(
                title=f"log10 density [{units.unit_of('density')}]",
                color="white",
                vertical=True,
                position_x=0.86,
                position_y=0.1,
                height=0.7,
            ),
        )
        camera = fit_camera(
            np.array([[0.0] * 3, [VOXELS - 1.0] * 3]), opts.size, "oblique", region=(0.03, 0.82, 0.04, 0.9)
        )
        pl.camera_position = camera.as_pyvista()
        pl.camera.view_angle = camera.view_angle
        edge_label = pl.add_text("", position=(12, 12), font_size=max(8, opts.size[1] // 60), color="#bbbbbb")
        text = pl.add_text("", position=(12, opts.size[1] - 40), font_size=max(8, opts.size[1] // 45), color="white")
        timefmt = TimeFormatter(
            units.time, max(abs(run.frames[self.indices[0]][0]), abs(run.frames[self.indices[-1]][0]))
        )
        todo = self.indices if want_movie else sorted(still_at)
        try:
            movie = MovieWriter(movie_path, opts.fps, opts.size, fmt) if want_movie else None
            with movie if movie is not None else contextlib.nullcontext():
                for i in frame_bar(todo, opts.progress):
                    f = self.frame(i)
                    image.point_data["log_density"][:] = np.clip(grid_of(i), clim[0], clim[1]).ravel(order="F")
                    edge_label.input = f"cube edge {scale_text(cubes[i][1] * VOXELS, units.length)}"
                    image.Modified()
                    moment = self.moments.get(i)
                    text.input = timefmt(f.time) + (f"   {moment}" if moment else "")
                    pl.render()
                    img = np.ascontiguousarray(pl.screenshot(return_img=True)[..., :3])
                    if movie is not None:
                        movie.append(img)
                    if i in still_at:
                        save_png(still_at[i], img)
                        res.stills.append(still_at[i])
        finally:
            pl.close()
        if movie is not None:
            res.movie, res.movie_format, res.movie_frames = movie_path, fmt, movie.count
        res.notes.append(f"volume {VOXELS}^3 voxels following the bodies, log10 density {clim[0]:.2f}..{clim[1]:.2f}")
