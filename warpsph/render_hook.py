"""Rendering at the end of a run (scene section ``render``), in a separate process.

The simulator never imports pyvista: it starts ``python -m render OUT_DIR``, which reads the
``render`` section from the run's resolved scene.yaml itself.
"""

from __future__ import annotations

import subprocess
import sys


def render_outputs(out_dir) -> int:
    """Render a finished run's folder; returns the renderer's exit code."""
    sys.stdout.flush()  # the run's summary before the renderer's lines
    sys.stderr.flush()
    return subprocess.call([sys.executable, "-m", "render", str(out_dir)])
