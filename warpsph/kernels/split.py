"""Which particle a thread of a split launch handles (see warpsph/model/parallel.py).

A pair-loop kernel launched as ``parts`` separate launches (one per host thread) takes the
particles in blocks of SPLIT_BLOCK, dealt round-robin: part p handles blocks p, p + parts, ...
Neighbouring particles (which cost about the same) are spread over all parts, and each particle
is computed exactly as in a single launch (parts = 1, where the index is the thread id), so the
results do not depend on the number of parts.
"""

import warp as wp

#: Small enough that the blocks deal evenly at a few hundred particles (600 particles: 38 blocks,
#: 304 against 296 particles on two threads; blocks of 64 gave 320 against 280), large enough that
#: a thread's consecutive particles still share their neighbours in cache.
SPLIT_BLOCK = 16


@wp.func
def split_index(tid: int, part: int, parts: int) -> int:
    return ((tid // 16) * parts + part) * 16 + tid % 16  # SPLIT_BLOCK
