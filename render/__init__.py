"""Off-screen rendering of warpsph output folders (pyvista / VTK, matplotlib).

Reads only what a run wrote (frames.pvd + frames/*.vtp, snapshots/*.hdf5, scene.yaml,
diagnostics.csv), so it can be rerun without simulating; the simulator never imports this package.
3-D runs are drawn from SPH maps (render/maps.py, Warp kernels; docs/rendering.md).

    python -m render OUT_DIR [--style maps|particles|volume] [--panels xy,xz] [--movie FILE.mp4] [--stills]
                             [--color-by density|internal_energy|pressure|body] [--size 1280x720] [--overwrite] ...

    from render import render_run, profiles_figure
    render_run("out/collision", color_by="body", panels="xy,xz")

Importing ``render`` itself is light: pyvista is loaded only when a frame is rendered.
"""

from __future__ import annotations

__all__ = ["render_run", "profiles_figure", "RenderError", "RenderOptions", "RenderResult", "main"]


def __getattr__(name):
    if name in ("render_run", "RenderResult", "build_options"):
        from render import api

        return getattr(api, name)
    if name == "profiles_figure":
        from render.profiles import profiles_figure

        return profiles_figure
    if name == "RenderError":
        from render.errors import RenderError

        return RenderError
    if name == "RenderOptions":
        from render.options import RenderOptions

        return RenderOptions
    if name == "main":
        from render.cli import main

        return main
    raise AttributeError(f"module 'render' has no attribute {name!r}")
