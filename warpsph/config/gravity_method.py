"""Which self-gravity sum a run uses (``gravity.method``), decided without the gravity kernels.

Kept apart from terms/self_gravity.py so that the thread policy (parallel.pair_candidates) and the term
registry can ask without importing (and compiling) the gravity modules.
"""

from __future__ import annotations

#: ``method: auto`` uses the tree from this many particles on. Measured on this project's 2-core
#: CPU (one core, float64, planet-like clumps, adaptive softening, theta 0.5, leaf 8, group 16;
#: ``python benchmarks/bench_gravity.py --break-even``): the two cost the same at about 600
#: particles (9 ms per evaluation), the tree is 1.3x faster at 1000, 2x at 2000, 4x at 5000.
#: The switch sits at 1000, where the tree's gain starts to matter: below it the exact sum costs
#: at most 20 ms per evaluation (and the shipped 300-particle scenes stay on it).
TREE_ABOVE = 1000


def resolve_method(method: str, count: int) -> str:
    """``auto`` -> ``tree`` from TREE_ABOVE particles on, else ``direct``."""
    if method == "auto":
        return "tree" if count >= TREE_ABOVE else "direct"
    return method
