"""Shared test set-up: a stable Warp kernel cache, the repository paths, small helpers."""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("WARP_CACHE_PATH", str(ROOT / ".warp_cache"))
os.environ.setdefault("MPLBACKEND", "Agg")
# relaxed planets are cached; keep the test suite's out of the user's home folder
os.environ.setdefault("WARPSPH_CACHE_DIR", str(ROOT / ".warp_cache" / "relaxed"))
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # benchmarks/ (brute-force references) import from the root

import warp as wp  # noqa: E402

wp.config.log_level = wp.LOG_ERROR

SCENES = ROOT / "scenes"
