"""warpsph: smoothed particle hydrodynamics of compressible gas with NVIDIA Warp kernels.

Library use (what the command line does)::

    import warpsph
    scene = warpsph.load_scene("scenes/sod.yaml", overrides={"initial.particles": 1600})
    result = warpsph.run(scene, out_dir="out/sod1600")
    result.summary["l1_errors"], result.final["density"]
    later = warpsph.load_results("out/sod1600")   # summary, diagnostics rows, last snapshot
"""

import os as _os

import warp as _wp

# Warp logs module loads and, on machines without CUDA, a driver warning: silence below errors
# unless WARPSPH_VERBOSE_WARP is set.
if not _os.environ.get("WARPSPH_VERBOSE_WARP"):
    _wp.config.log_level = _wp.LOG_ERROR

from .config.scene import Scene, load_scene  # noqa: E402
from .errors import Interrupted, NumericalError, OutputError, SceneError  # noqa: E402
from .io.snapshot import read_snapshot  # noqa: E402
from .results import load_results  # noqa: E402
from .run import RunResult, Simulation, resume, run  # noqa: E402
from .version import __version__  # noqa: E402

__all__ = [
    "load_scene",
    "run",
    "resume",
    "load_results",
    "read_snapshot",
    "Scene",
    "Simulation",
    "RunResult",
    "SceneError",
    "NumericalError",
    "OutputError",
    "Interrupted",
    "__version__",
]
