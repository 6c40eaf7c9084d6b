"""The console of the command lines (python -m warpsph, python -m render): it may fail, the run
may not.

A run's results are its files; what it prints is a courtesy. A console can be closed (``>&-``),
full (``>/dev/full``), a pipe whose reader went away, or a terminal that was hung up (EIO). Then:

* :func:`guard_standard_streams`, called before anything else opens a file: a closed descriptor
  0, 1 or 2 is opened on /dev/null, so that no file the run opens later gets that number (its
  bytes would otherwise be where a child process's print goes);
* sys.stdout and sys.stderr become :class:`ConsoleStream`: the first write or flush that fails
  points that descriptor at /dev/null and every later line is dropped silently, for this
  process, the interpreter's own last flush and any child it starts (the renderer).
"""

from __future__ import annotations

import io
import os
import sys


def _devnull_onto(fd: int) -> None:
    """Make descriptor ``fd`` refer to /dev/null (it may be closed or open on a broken sink)."""
    null = os.open(os.devnull, os.O_RDWR)
    if null != fd:
        os.dup2(null, fd, inheritable=True)
        os.close(null)
    else:
        os.set_inheritable(fd, True)


class ConsoleStream(io.TextIOBase):
    """A text stream that drops what it cannot write (see the module docstring)."""

    def __init__(self, stream, fd: int):
        super().__init__()
        self.stream, self.fd, self.broken = stream, fd, stream is None

    def _fail(self) -> None:
        self.broken = True
        try:
            _devnull_onto(self.fd)
            self.stream.flush()  # what is still buffered now goes to /dev/null, not to a later flush
        except (OSError, ValueError, AttributeError):
            pass

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                return self.stream.write(text)
            except (OSError, ValueError):  # full, hung up, broken pipe; ValueError: a closed file
                self._fail()
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self.stream.flush()
            except (OSError, ValueError):
                self._fail()

    def isatty(self) -> bool:
        try:
            return not self.broken and self.stream.isatty()
        except (OSError, ValueError):
            return False

    def writable(self) -> bool:
        return True

    def fileno(self) -> int:
        return self.fd

    @property
    def encoding(self):
        return getattr(self.stream, "encoding", "utf-8")

    @property
    def errors(self):
        return getattr(self.stream, "errors", "strict")


def guard_standard_streams() -> None:
    """Open closed standard descriptors on /dev/null and wrap sys.stdout / sys.stderr."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:  # closed (EBADF)
            _devnull_onto(fd)
    for name, fd in (("stdout", 1), ("stderr", 2)):
        stream = getattr(sys, name)
        if not isinstance(stream, ConsoleStream):
            setattr(sys, name, ConsoleStream(stream, fd))
