"""The run's progress display: tqdm's bar on a terminal, a line per tenth of the run otherwise.

On a terminal tqdm redraws one bar in place. Where stderr is a file or a pipe (a batch job's log,
a study point), redraws would pile up as hundreds of lines, so :class:`LineProgress` writes one
line each time another 10 % of the simulated time is done and the 100 % line once, at the end;
it offers the part of tqdm's interface the time loop uses (``n``, ``total``, ``update``,
``set_postfix_str``, ``close``).
"""

from __future__ import annotations

import sys
import time


class LineProgress:
    """One line per ``step`` fraction of ``total`` (simulated time), 100 % only when it is reached."""

    def __init__(self, total: float, initial: float = 0.0, file=None, step: float = 0.1):
        self.total, self.n, self.file, self.step = float(total), float(initial), file or sys.stderr, step
        self.postfix = ""
        self.started = time.perf_counter()
        self.next_mark = (int(self.fraction / step + 1e-9) + 1) * step  # the first tenth not yet reached

    @property
    def fraction(self) -> float:
        return self.n / self.total if self.total > 0 else 1.0

    def set_postfix_str(self, text: str, refresh: bool = False) -> None:
        self.postfix = text

    def update(self, delta: float) -> None:
        self.n += delta
        if self.fraction >= self.next_mark - 1e-9 and self.next_mark < 1.0 - 1e-9:
            self._line()
            while self.next_mark <= self.fraction + 1e-9:
                self.next_mark += self.step

    def close(self) -> None:
        if self.fraction >= 1.0 - 1e-9:
            self._line()

    def _line(self) -> None:
        elapsed = time.perf_counter() - self.started
        share = min(self.fraction, 1.0)
        left = f", ~{elapsed * (1.0 - share) / share:.0f} s left" if 0 < share < 1 else ""
        postfix = f", {self.postfix}" if self.postfix else ""
        print(
            f"{100 * share:3.0f}% t={self.n:.4g}/{self.total:.4g}{postfix} ({elapsed:.0f} s{left})",
            file=self.file,
            flush=True,
        )


def progress_bar(total: float, initial: float, file=None):
    """tqdm's bar when ``file`` (default stderr) is a terminal, else a LineProgress."""
    file = file or sys.stderr
    if getattr(file, "isatty", lambda: False)():
        from tqdm import tqdm

        return tqdm(
            total=total,
            initial=initial,
            unit="t",
            file=file,
            bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} [{elapsed}<{remaining}] {postfix}",
        )
    return LineProgress(total, initial, file)
