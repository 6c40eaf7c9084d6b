"""Deterministic device reductions into the slots of one small array read once per step."""

from __future__ import annotations

import warp as wp

from .kernels import reduce as rk

# Chunk length of the first reduction pass: long enough that the second pass is short, short
# enough that a GPU still gets n/chunk parallel threads.
_CHUNK = 1024


class Reducer:
    """min / max / sum of device arrays of one scalar type into ``self.slots``."""

    SLOTS = ("dt", "error", "bad", "h_max", "dt_max", "next_tick", "active", "unfit")

    def __init__(self, length: int, scalar_type, device):
        self.length = length
        self.device = device
        self.chunk = _CHUNK if length > _CHUNK else max(1, length)
        self.n_chunks = (length + self.chunk - 1) // self.chunk
        self.partial = wp.zeros(self.n_chunks, dtype=scalar_type, device=device)
        self.slots = wp.zeros(len(self.SLOTS), dtype=scalar_type, device=device)

    def _run(self, values: wp.array, op: int, slot: str) -> None:
        wp.launch(rk.reduce_chunks, dim=self.n_chunks, inputs=[values, self.length, self.chunk, op, self.partial], device=self.device)
        wp.launch(rk.reduce_final, dim=1, inputs=[self.partial, self.n_chunks, op, self.slots, self.SLOTS.index(slot)], device=self.device)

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
