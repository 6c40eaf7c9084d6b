"""Where render writes: only its own names (the movie, stills/, maps/, profiles.png), an existing
one only with ``--overwrite``, and nothing through a symbolic link: not the run folder, not a
subfolder, not a target, not the movie's partial file (the rule of warpsph/io/run_folder.py).
Checked before any work, so that a refusal leaves everything as it was.
"""

from __future__ import annotations

import os
from pathlib import Path

from render.errors import RenderError


def _on_the_way(run_dir: Path, target: Path) -> list[Path]:
    """The paths from ``run_dir`` down to ``target`` (inside it), or ``target`` alone (elsewhere:
    a ``--movie`` the user placed, whose folders are the user's)."""
    root, full = Path(os.path.abspath(run_dir)), Path(os.path.abspath(target))
    try:
        parts = full.relative_to(root).parts
    except ValueError:
        return [target]
    return [run_dir.joinpath(*parts[: k + 1]) for k in range(len(parts))]


def _link_error(path: Path, what: str) -> RenderError:
    return RenderError(
        f"{path}: {what} is a symbolic link (to {os.readlink(path)}); render writes nothing "
        "through a link (remove the link, or render elsewhere)"
    )


def check_targets(run_dir, targets, overwrite: bool, partial=()) -> None:
    """Refuse (RenderError) an existing target without ``overwrite``, and a link anywhere on the
    way to a target or to a ``partial`` (temporary) file."""
    run_dir = Path(run_dir)
    if run_dir.is_symlink():
        raise RenderError(
            f"{run_dir}: the run folder is a symbolic link (to {os.readlink(run_dir)}); render "
            f"writes nothing through a link: give the folder itself, {run_dir.resolve()}"
        )
    for target in [*targets, *partial]:
        for path in _on_the_way(run_dir, Path(target)):
            if path.is_symlink():
                raise _link_error(path, "a folder render writes in" if path != Path(target) else "an output")
    for target in targets:
        if not overwrite and os.path.lexists(target):
            raise RenderError(f"{target} exists; pass --overwrite to replace it")
