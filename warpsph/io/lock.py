"""One process at a time per output folder: an advisory lock on OUT/.lock (fcntl.flock).

A run holds the lock from the moment its folder exists until it ends; ``--resume`` takes it
before it reads anything. The kernel drops the lock when the process ends (even on kill -9), so a
stale lock file never blocks a later run: only a live holder does.
"""

from __future__ import annotations

import fcntl
from pathlib import Path

from ..errors import OutputError, SceneError

LOCK_NAME = ".lock"


class FolderLock:
    """Hold the lock of ``folder`` (exclusive, non-blocking) until ``release``, until this object
    is dropped (its file closes), or until the process ends."""

    def __init__(self, folder):
        self.path = Path(folder) / LOCK_NAME
        try:
            self.file = open(self.path, "a")
        except OSError as exc:
            raise OutputError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(self.file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.file.close()
            raise SceneError(
                f"{folder}: another warpsph process is using this folder (it holds {self.path}); wait for it to end"
            ) from None
        except OSError:  # a file system without locks (some network mounts): go on unlocked
            pass

    def release(self) -> None:
        self.file.close()  # closing drops the flock
