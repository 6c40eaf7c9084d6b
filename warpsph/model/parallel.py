"""Using every CPU core: the heavy pair loops are split over host threads.

Warp runs a CPU kernel on one thread, and a CPU launch (or the replay of a captured CPU graph)
releases Python's GIL. So a pair-loop kernel launched as ``parts`` launches, each over every
parts-th block of particles (kernels/split.py), runs on ``parts`` cores at once when each launch
is issued from its own host thread. Each particle is computed exactly as in one launch, so the
results are identical for any number of threads.

A step is a sequence of *segments*: serial launches (hash-grid builds, the last fold of a
reduction), split launches (density, forces, gravity) and row segments (``with launcher.rows():``,
per-particle kernels between them: the integrator's row updates, the 1-D neighbour reach, the
step limits and flags, the first pass of their reductions). A row segment is split in contiguous
ranges of whole reduction chunks (reduction.CHUNK rows): each thread runs every launch of the
segment on its own rows, one after another, so the segment pays one hand-off however many
launches it holds. While a step is captured (integrators.StepGraphs), each serial run of
launches becomes one graph and each part of a split launch a graph of its own; a replay launches the serial
graphs in order and the parts of a split segment side by side, waiting for all of them (the
barrier between phases) before the next segment.

Threads: ``WARPSPH_THREADS`` (default: the cores this process may use); 1 on a GPU, where one
launch already fills the device, and where a pair loop visits fewer than SPLIT_ABOVE x
TUBE_CANDIDATES pair candidates, where the per-phase hand-off (about 60 us on this project's CPU) takes most of what
splitting saves.
"""

from __future__ import annotations

import contextlib
import os
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import warp as wp

from warpsph.config.gravity_method import resolve_method
from warpsph.kernels.split import SPLIT_BLOCK
from warpsph.model import reduction

#: Split pair loops from this many particles on, for a 1-D tube's ~21 pair candidates per
#: particle. A split phase costs about 60 us of hand-off on this project's CPU; a density pass
#: of the lab tube gains 1.09x at 400 particles, 1.59x at 2048 and 1.95x at 20 000
#: (benchmarks/bench_threads.py).
SPLIT_ABOVE = 2048
#: ... that is, from SPLIT_ABOVE x TUBE_CANDIDATES pair candidates per pass on (particles x
#: candidates per particle): a 3-D gas visits ~380 candidates per particle
#: (benchmarks/bench_neighbours.py), a direct gravity sum N - 1, so their loops are split from
#: a few hundred particles on (the 2 x 300 collision, benchmarks/bench_small_runs.py).
TUBE_CANDIDATES = 21


#: pair candidates per particle of a density or force pass, by dimension (measured: the 1-D
#: tube 21, a 3-D planet ~380 (benchmarks/bench_neighbours.py); 2-D between them)
CANDIDATES = {1: TUBE_CANDIDATES, 2: 90, 3: 380}


def pair_candidates(params, count: int, dimension: int) -> int:
    """Pair candidates per particle of a run's heaviest pair loop (``params``: params.Params):
    the hydro passes', or the direct gravity sum's N - 1 (what decides whether splitting pays,
    see SPLIT_ABOVE)."""
    candidates = CANDIDATES[dimension]
    if params.gravity is not None and resolve_method(params.gravity.method, count) == "direct":
        candidates = max(candidates, count - 1)
    return candidates


def available_threads() -> int:
    env = os.environ.get("WARPSPH_THREADS")
    if env:
        try:
            value = int(env)
        except ValueError:
            raise ValueError(f"WARPSPH_THREADS must be a positive integer, got {env!r}") from None
        if value < 1:
            raise ValueError(f"WARPSPH_THREADS must be a positive integer, got {env!r}")
        return value
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


class RowLaunch(NamedTuple):
    """A row-local kernel launch of a row segment (see Launcher.rows)."""

    kernel: object
    inputs: list
    outputs: list

    def run(self, launcher: "Launcher", first: int, last: int, chunks) -> None:
        """Launch on rows first .. last - 1: views of the per-particle arrays (``chunks`` unused)."""
        n, device = launcher.count, launcher.device
        if first == 0 and last == n:
            wp.launch(self.kernel, dim=n, inputs=self.inputs, outputs=self.outputs, device=device)
            return
        view = lambda x: x[first:last] if isinstance(x, wp.array) and x.shape[0] == n else x  # noqa: E731
        wp.launch(
            self.kernel,
            dim=last - first,
            inputs=[view(x) for x in self.inputs],
            outputs=[view(x) for x in self.outputs],
            device=device,
        )

    def final(self) -> None:
        """Nothing after the segment."""


class RowReduce(NamedTuple):
    """A reduction of per-particle values in a row segment: its chunks in the segment, the fold
    of their partials after it."""

    reducer: object  # reduction.Reducer
    values: object
    op: int  # kernels/reduce.OP_*
    slot: str

    def run(self, launcher: "Launcher", first: int, last: int, chunks) -> None:
        """Fold the chunks of rows first .. last - 1 (``chunks``: their indices; None: all)."""
        self.reducer.chunks(self.values, self.op, self.slot, *(chunks or ()))

    def final(self) -> None:
        self.reducer.final(self.op, self.slot)


class Launcher:
    """Issues split launches for ``count`` particles on ``device`` and records captured steps."""

    def __init__(self, device, count: int, threads: int | None = None, candidates: int = TUBE_CANDIDATES):
        """``candidates``: pair candidates per particle of the heaviest pair loop (sets whether
        splitting pays, see SPLIT_ABOVE)."""
        self.device = wp.get_device(device)
        self.count = int(count)
        if threads is None:
            threads = (
                available_threads()
                if self.device.is_cpu and self.count * candidates >= SPLIT_ABOVE * TUBE_CANDIDATES
                else 1
            )
        self.parts = max(1, min(int(threads), (self.count + SPLIT_BLOCK - 1) // SPLIT_BLOCK))
        self.max_parts = self.parts
        self._pool = ThreadPoolExecutor(self.parts - 1, thread_name_prefix="warpsph") if self.parts > 1 else None
        self._loaded = set()  # split launches run once sequentially (Warp loads their modules)
        self._segments = None  # while capturing: the recorded segments
        self._rows = None  # inside ``with rows():`` the launches collected for the segment

    def use_threads(self, threads: int) -> None:
        """Split into ``threads`` parts from now on (at most the count this launcher was made
        for; benchmarks compare thread counts on one model). Captured steps must be recaptured."""
        self.parts = max(1, min(int(threads), self.max_parts))

    def dim(self, parts: int, count: int | None = None) -> int:
        """Launch dimension of one part: whole blocks, the kernels skip indices >= count."""
        count = self.count if count is None else count
        if parts == 1:
            return count
        blocks = (count + SPLIT_BLOCK - 1) // SPLIT_BLOCK
        return ((blocks + parts - 1) // parts) * SPLIT_BLOCK

    def split(self, name: str, launch, count: int | None = None) -> None:
        """Issue ``launch(part, parts, dim)`` for every part (see the module docstring); ``count``
        is the number of items split (default: the particles)."""
        parts = self.parts
        if parts == 1:
            launch(0, 1, self.count if count is None else count)
            return
        dim = self.dim(parts, count)
        self._issue(name, [lambda part=part: launch(part, parts, dim) for part in range(parts)])

    def _issue(self, name: str, calls) -> None:
        """Run the parts' ``calls`` of one segment: recorded as one graph each while capturing,
        one after another the first time (Warp loads the modules), else side by side."""
        if self._segments is not None:
            self._segments.append(("serial", wp.capture_end(device=self.device)))
            graphs = []
            for call in calls:
                wp.capture_begin(device=self.device)
                try:
                    call()
                finally:
                    graphs.append(wp.capture_end(device=self.device))
            self._segments.append(("split", graphs))
            wp.capture_begin(device=self.device)
            return
        if name not in self._loaded:
            self._loaded.add(name)
            for call in calls:
                call()
            return
        self._side_by_side(calls)

    # ------------------------------------------------------------------ row segments

    def row_ranges(self) -> list[tuple[int, int]]:
        """The (first, last) reduction chunks of each thread's rows: whole chunks, as even as
        they divide (one range, all rows, below two chunks or on one thread)."""
        chunk = reduction.CHUNK
        chunks = (self.count + chunk - 1) // chunk if self.count > chunk else 1
        parts = max(1, min(self.parts, chunks))
        return [(p * chunks // parts, (p + 1) * chunks // parts) for p in range(parts)]

    @contextlib.contextmanager
    def rows(self):
        """A row segment: the row_launch and row_reduce calls inside the block are issued at its
        end, split over the threads by rows (see the module docstring). Every kernel in it must
        be row-local: thread i reads and writes only row i of the per-particle arrays (every
        array argument whose first dimension is the particle count) and otherwise only reads
        arrays that no launch of the segment writes; no atomics (Warp's CPU atomics are not
        atomic across host threads). Reductions fold their chunks in the segment and their
        partials after it, so no launch of a segment may read a slot reduced in it. Any other
        launch issued inside the block would run before the segment's: there are none. A block
        inside a block joins it."""
        if self._rows is not None:
            yield self
            return
        self._rows = []
        try:
            yield self
            records = self._rows
        finally:
            self._rows = None
        ranges, chunk = self.row_ranges(), reduction.CHUNK
        if len(ranges) == 1 or not records:
            for record in records:
                record.run(self, 0, self.count, None)
                record.final()
            return

        def share(first: int, last: int) -> None:  # one thread's rows: chunks first .. last - 1
            for record in records:
                record.run(self, first * chunk, min(last * chunk, self.count), (first, last))

        name = ("rows",) + tuple(r.kernel.key if isinstance(r, RowLaunch) else r.slot for r in records)
        self._issue(name, [lambda first=first, last=last: share(first, last) for first, last in ranges])
        for record in records:
            record.final()

    def row_launch(self, kernel, inputs, outputs=()) -> None:
        """Launch a row-local kernel over all particles (inside ``rows()``: in the segment)."""
        self._row(RowLaunch(kernel, list(inputs), list(outputs)))

    def row_reduce(self, reducer, values, op: int, slot: str) -> None:
        """reducer.min/max/sum (op: kernels/reduce.OP_*) of per-particle ``values`` into ``slot``."""
        self._row(RowReduce(reducer, values, op, slot))

    def _row(self, record) -> None:
        if self._rows is None:
            record.run(self, 0, self.count, None)
            record.final()
        else:
            self._rows.append(record)

    def _side_by_side(self, calls) -> None:
        futures = [self._pool.submit(call) for call in calls[1:]]
        try:
            calls[0]()
        finally:
            for f in futures:
                f.result()

    # ------------------------------------------------------------------ captured steps

    def capture(self, launches) -> "Program":
        """Capture ``launches()`` into a Program (serial graphs and split segments)."""
        self._segments = []
        wp.capture_begin(device=self.device)
        try:
            launches()
        finally:
            last = wp.capture_end(device=self.device)
            segments, self._segments = self._segments, None
        segments.append(("serial", last))
        return Program(self, segments)


class Program:
    """A captured step: replays its segments in order, split ones side by side."""

    def __init__(self, launcher: Launcher, segments):
        self.launcher = launcher
        self.segments = segments

    def replay(self) -> None:
        for kind, graph in self.segments:
            if kind == "serial":
                wp.capture_launch(graph)
            else:
                self.launcher._side_by_side([lambda g=g: wp.capture_launch(g) for g in graph])
