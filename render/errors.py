"""The error types the renderer raises; the command line prints each as one line.

RenderError        bad arguments, an output folder without frames, a file that would be
                   overwritten: exit 2.
RenderOutputError  an output (map, still, movie, figure) that could not be written: full disk,
                   no permission, the file-size limit (ulimit -f), a movie encoder that stopped:
                   exit 4, naming the file.
"""

from __future__ import annotations

import contextlib


class RenderError(ValueError):
    """Bad arguments, an output folder without frames, or a file that would be overwritten.

    The message is one line naming what is wrong.
    """

    exit_code = 2


class RenderOutputError(RenderError):
    """An output file could not be written; the message names it and why."""

    exit_code = 4


@contextlib.contextmanager
def writing(path):
    """Writing ``path``: an OSError becomes a RenderOutputError naming the file (the atomic
    writers have removed their temporary file by then)."""
    try:
        yield
    except FileExistsError as exc:  # making its folder, where a file of that name is
        raise RenderOutputError(f"cannot write {path}: {exc.filename} is a file, not a folder") from None
    except OSError as exc:
        raise RenderOutputError(
            f"cannot write {path}: {exc.strerror or str(exc).splitlines()[0] or type(exc).__name__}"
        ) from None
