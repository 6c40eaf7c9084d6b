"""Deterministic device reductions into the slots of one small array read once per step."""

from __future__ import annotations

import warp as wp

from warpsph.kernels import reduce as rk

#: Chunk length of the first reduction pass: long enough that the second pass is short, short
#: enough that a GPU still gets n/chunk parallel threads. The row-local segments of a step are
#: split over host threads in whole chunks (parallel.Launcher.rows), so that each thread also
#: folds the chunks of its own rows.
CHUNK = 1024


class Reducer:
    """min / max / sum of device arrays of one scalar type into ``self.slots``.

    A reduction is two launches: :meth:`chunks` folds each chunk of the values into a partial
    result (one array of partials per slot, so that several reductions can be in flight in one
    segment of a step), :meth:`final` folds the partials into the slot."""

    SLOTS = ("dt", "error", "bad", "h_max", "dt_max", "next_tick", "active", "unfit", "dt_gravity")

    def __init__(self, length: int, scalar_type, device):
        self.length = length
        self.device = device
        self.chunk = CHUNK if length > CHUNK else max(1, length)
        self.n_chunks = (length + self.chunk - 1) // self.chunk
        self.partials = {name: wp.zeros(self.n_chunks, dtype=scalar_type, device=device) for name in self.SLOTS}
        self.slots = wp.zeros(len(self.SLOTS), dtype=scalar_type, device=device)

    def chunks(self, values: wp.array, op: int, slot: str, first: int = 0, last: int | None = None) -> None:
        """Fold chunks ``first`` .. ``last`` - 1 (default: all) of ``values`` into the slot's partials."""
        partial = self.partials[slot]
        last = self.n_chunks if last is None else last
        n = self.length
        if first > 0 or last < self.n_chunks:  # a thread's share of a split segment: views of its rows
            start, stop = first * self.chunk, min(last * self.chunk, self.length)
            values, partial, n = values[start:stop], partial[first:last], stop - start
        wp.launch(rk.reduce_chunks, dim=last - first, inputs=[values, n, self.chunk, op, partial], device=self.device)

    def final(self, op: int, slot: str) -> None:
        """Fold the slot's partials into the slot."""
        wp.launch(
            rk.reduce_final,
            dim=1,
            inputs=[self.partials[slot], self.n_chunks, op, self.slots, self.SLOTS.index(slot)],
            device=self.device,
        )

    def _run(self, values: wp.array, op: int, slot: str) -> None:
        self.chunks(values, op, slot)
        self.final(op, slot)

    def min(self, values, slot):
        self._run(values, rk.OP_MIN, slot)

    def max(self, values, slot):
        self._run(values, rk.OP_MAX, slot)

    def sum(self, values, slot):
        self._run(values, rk.OP_SUM, slot)

    def read(self) -> dict:
        """The one device->host copy of a step: all slots at once."""
        values = self.slots.numpy()
        return {name: float(values[k]) for k, name in enumerate(self.SLOTS)}
