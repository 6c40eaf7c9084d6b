"""The renderer's progress bar over frames: redrawn in place on a terminal; where stderr is a
file or a pipe (a run's log), redrawn at most every 10 s so a log keeps a handful of updates
rather than one per frame."""

from __future__ import annotations

import sys


def frame_bar(frames, enabled: bool):
    from tqdm import tqdm

    interactive = sys.stderr.isatty()
    return tqdm(
        frames,
        desc="render",
        unit="frame",
        disable=not enabled,
        file=sys.stderr,
        mininterval=0.1 if interactive else 10.0,
    )
