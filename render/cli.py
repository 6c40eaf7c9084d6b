"""Command line: ``python -m render OUT_DIR [options]``.

With no options (and no ``render`` section in OUT_DIR/scene.yaml) a 3-D run gives SPH maps of
every frame (OUT_DIR/maps/map_NNNNN.hdf5), the movie OUT_DIR/movie.mp4 drawn from them, and
stills (OUT_DIR/stills/); a 1-D run gives the profile figure OUT_DIR/profiles.png. What is made: each of movie / stills
that is asked for (a flag, or the scene's render.movie / render.stills; a flag wins over the scene for its own key);
when only one of them is asked for, the other is off; when neither is, both are made. The map
files are made unless --no-maps, or a movie or stills flag is given without --maps.
Exit codes: 0 done, 2 bad arguments / nothing to render / a file would be overwritten.
"""

from __future__ import annotations

import argparse
import sys

from render.errors import RenderError

_OPTIONAL = {"pyvista", "vtk", "vtkmodules", "imageio", "imageio_ffmpeg", "h5py", "yaml", "matplotlib", "tqdm"}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise RenderError(message)

    def parse_args(self, args=None, namespace=None):
        from warpsph.argparsing import empty_value

        namespace = super().parse_args(args, namespace)
        message = empty_value(self, namespace)  # '--movie ""' is no movie path, not the default
        if message:
            raise RenderError(message)
        return namespace


def make_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m render",
        description="Render a warpsph output folder (frames.pvd + snapshots) off-screen: a movie and "
        "stills for 3-D runs, the profile figure for 1-D runs. Defaults come from the scene's "
        "'render' section (OUT_DIR/scene.yaml), then these flags.",
    )
    p.add_argument("out_dir", metavar="OUT_DIR", help="output folder of a run")
    p.add_argument("--movie", metavar="FILE", help="movie file (.mp4, or .gif); default OUT_DIR/movie.mp4")
    p.add_argument("--no-movie", action="store_true", help="no movie")
    p.add_argument(
        "--stills",
        action="store_true",
        help="write stills to OUT_DIR/stills/: at first contact, maximum separation and the end "
        "of a collision (from diagnostics.csv), else the first, middle and last frame",
    )
    p.add_argument("--no-stills", action="store_true", help="no stills")
    p.add_argument("--still-frames", metavar="I,J,..", help="frame indices for the stills (negative: from the end)")
    p.add_argument(
        "--style",
        choices=["maps", "particles", "volume"],
        help="maps: SPH surface-density maps (default); particles: spheres or points "
        "(the default when a particle-only flag such as --mode or --view is given); "
        "volume: a 3-D volume rendering of the SPH density",
    )
    p.add_argument(
        "--panels", metavar="xy[,xz]", help="maps: face-on x-y (default), or two panels side by side, e.g. xy,xz"
    )
    p.add_argument(
        "--map",
        choices=["surface_density", "slice"],
        help="maps: the line-of-sight projection (default) or a thin slice of the density",
    )
    p.add_argument(
        "--slice-at", type=float, metavar="Z", help="maps: the slice's position along the line of sight (default 0)"
    )
    p.add_argument(
        "--camera-motion",
        choices=["follow", "fixed"],
        help="maps: the view follows and zooms smoothly with the bodies (default), or stays fixed; "
        "either way at least 99 %% of the mass is in view in every frame",
    )
    p.add_argument(
        "--maps",
        action="store_true",
        help="write the maps as data, OUT_DIR/maps/map_NNNNN.hdf5 (made by default when no movie or "
        "stills flag is given)",
    )
    p.add_argument("--no-maps", action="store_true", help="do not write OUT_DIR/maps/map_NNNNN.hdf5")
    p.add_argument(
        "--exact-maps",
        action="store_true",
        help="maps: evaluate every particle at every pixel (default: particles whose support is wider "
        "than 32 pixels are evaluated on coarser pixels and interpolated, within 1.1 %% of their peak)",
    )
    p.add_argument("--device", help="Warp device for the maps: cpu (default) or cuda:0")
    p.add_argument(
        "--color-by",
        choices=["density", "internal_energy", "pressure", "body"],
        help="colour quantity (maps: body when the run has bodies, else density; particles: density)",
    )
    p.add_argument("--size", metavar="WxH", help="image size in pixels (default 1280x720)")
    p.add_argument("--fps", type=float, help="movie frames per second (default 24)")
    p.add_argument(
        "--mode",
        choices=["auto", "spheres", "points"],
        help="particles as spheres sized by smoothing length, or points (auto: points above 50000 particles)",
    )
    p.add_argument(
        "--view",
        choices=["auto", "top", "front", "side", "oblique"],
        help="camera direction (auto: top for flat runs, else oblique)",
    )
    p.add_argument("--zoom", type=float, help="zoom factor on the auto-framed camera (>1: closer)")
    p.add_argument("--camera-position", metavar="X,Y,Z", help="camera position (overrides auto-framing)")
    p.add_argument("--focal-point", metavar="X,Y,Z", help="camera focal point (with --camera-position)")
    p.add_argument("--view-up", metavar="X,Y,Z", help="camera up direction (with --camera-position)")
    p.add_argument("--clim", metavar="LO,HI", help="colour range instead of the automatic one")
    p.add_argument(
        "--linear", action="store_true", help="linear colour scale (default log for density, pressure, energy)"
    )
    p.add_argument("--cmap", help="matplotlib colour map name (default plasma)")
    p.add_argument("--background", help="background colour (default black)")
    p.add_argument("--every", type=int, metavar="N", help="use every N-th frame")
    p.add_argument("--sphere-scale", type=float, metavar="F", help="sphere radius / smoothing length (default 0.5)")
    p.add_argument("--point-size", type=float, metavar="PX", help="point size in pixels in points mode")
    p.add_argument("--anti-aliasing", action="store_true", help="4x multisampling (slow on a CPU renderer)")
    p.add_argument("--overwrite", action="store_true", help="replace existing movie / stills / figure")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def options_from_args(args: argparse.Namespace) -> dict:
    """Option changes named on the command line (each overrides the same key of the scene's section)."""
    from pathlib import Path

    stills_flag = args.stills or args.still_frames is not None
    if stills_flag and args.no_stills:
        raise RenderError("--stills/--still-frames and --no-stills contradict each other")
    if args.movie is not None and args.no_movie:
        raise RenderError("--movie and --no-movie contradict each other")
    if args.maps and args.no_maps:
        raise RenderError("--maps and --no-maps contradict each other")
    changes = dict(
        movie=Path(args.movie) if args.movie is not None else None,
        make_movie=True if args.movie is not None else (False if args.no_movie else None),
        stills=True if stills_flag else (False if args.no_stills else None),
        still_frames=args.still_frames,
        style=args.style,
        panels=args.panels,
        map=args.map,
        slice_at=args.slice_at,
        maps=True if args.maps else (False if args.no_maps else None),
        device=args.device,
        camera_motion=args.camera_motion,
        exact_maps=True if args.exact_maps else None,
        color_by=args.color_by,
        size=args.size,
        fps=args.fps,
        mode=args.mode,
        view=args.view,
        zoom=args.zoom,
        camera_position=args.camera_position,
        focal_point=args.focal_point,
        view_up=args.view_up,
        clim=args.clim,
        log=False if args.linear else None,
        cmap=args.cmap,
        background=args.background,
        every=args.every,
        sphere_scale=args.sphere_scale,
        point_size=args.point_size,
        anti_aliasing=True if args.anti_aliasing else None,
        overwrite=True if args.overwrite else None,
        progress=False if args.no_progress else None,
    )
    return {k: v for k, v in changes.items() if v is not None}


def main(argv=None) -> int:
    """Run the command line; returns the exit code (0 ok, 2 bad input)."""
    from render.api import build_options, render_run
    from render.output import RunOutput

    try:
        args = make_parser().parse_args(argv)
        run = RunOutput(args.out_dir)
        opts = build_options(run.dir, run.scene.get("render"), **options_from_args(args))
        if run.dimension == 1 and (args.movie is not None or args.stills or args.still_frames is not None):
            raise RenderError(
                f"{run.dir}: a 1-D run has no movie or stills; it renders the profile figure profiles.png"
            )
        result = render_run(run, opts)
    except RenderError as exc:
        print(f"render: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except ModuleNotFoundError as exc:
        root = (exc.name or "").split(".")[0]
        if root not in _OPTIONAL:
            raise
        print(
            f"render: error: {root} is not installed; install the render extras: pip install 'warpsph-gas[render]'",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        print("render: interrupted", file=sys.stderr)
        return 130
    for note in result.notes:
        print(f"render: {note}", file=sys.stderr)
    if result.movie is not None:
        w, h = opts.size
        print(f"wrote {result.movie} ({result.movie_frames} frames, {w}x{h}, {opts.fps:g} fps, {result.movie_format})")
    if result.maps:
        print(f"wrote {len(result.maps)} maps: {result.maps[0].parent}/map_NNNNN.hdf5")
    for p in result.stills:
        print(f"wrote {p}")
    if result.profiles is not None:
        print(f"wrote {result.profiles}")
    return 0
