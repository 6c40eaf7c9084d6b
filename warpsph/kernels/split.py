"""Which particle a thread of a split launch handles (see warpsph/parallel.py).

A pair-loop kernel launched as ``parts`` separate launches (one per host thread) takes the
particles in blocks of SPLIT_BLOCK, dealt round-robin: part p handles blocks p, p + parts, ...
Neighbouring particles (which cost about the same) are spread over all parts, and each particle
is computed exactly as in a single launch (parts = 1, where the index is the thread id), so the
results do not depend on the number of parts.
"""

import warp as wp

SPLIT_BLOCK = 64


@wp.func
def split_index(tid: int, part: int, parts: int) -> int:
    return ((tid // 64) * parts + part) * 64 + tid % 64
