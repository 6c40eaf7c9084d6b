"""Errors that the command line maps to exit codes.

SceneError      bad input (scene, override, input file): exit 2, one line, nothing written.
NumericalError  a run met a non-finite value: exit 3, last good snapshot kept.
OutputError     a file could not be written (full disk, read-only folder): exit 4.
Interrupted     SIGINT/SIGTERM/SIGHUP: checkpoint written, exit 128 + the signal's number (130, 143, 129).
"""

import signal


class SceneError(ValueError):
    """Invalid user input. The message names the key path (or file) and what is allowed."""

    exit_code = 2


class NumericalError(RuntimeError):
    """A run produced a non-finite value; the message names step, time and quantity."""

    exit_code = 3


class OutputError(RuntimeError):
    """An output or checkpoint could not be written; names the path and the last checkpoint."""

    exit_code = 4


class Interrupted(RuntimeError):
    """The run stopped on a signal after writing a checkpoint."""

    def __init__(self, message: str, reason: str = "SIGINT"):
        super().__init__(message)
        self.reason = reason
        self.exit_code = 128 + int(getattr(signal.Signals, reason, signal.SIGINT))  # 130, 143, 129 (SIGHUP)
