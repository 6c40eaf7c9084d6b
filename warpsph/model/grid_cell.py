"""The hash-grid cell of individual time steps: the h whose support is the cell, chosen by cost.

The force pass's first query of particle i goes out to support r_i, r_i = min(reach_i, cap_l),
cap_l = h_cell 2^l the cap of i's h level l (neighbours.LevelGrids; the top level's cap is h_max),
on the ordinary grid, whose cells are support h_cell wide. reach_i is the largest h of the
supports containing x_i (the marks: kernels/pairs/reach_marks.py), or h_max without them
(ForceModel.INDIVIDUAL_MARKS off). The cell sets that query's cost:

    cells_i      = (2 r_i / h_cell + 1)^d            cells the query's box touches
    candidates_i = cells_i (support h_cell eta / h_i)^d   particles in them: n = (eta / h)^d
                                                          particles per unit volume where h = eta (m/rho)^(1/d)

A small cell puts the particles of large h in high levels, whose queries touch up to
(2^(l+1) + 1)^d cells (35 937 at level 4 in 3-D); a large cell makes the particles of small h
scan candidates far outside their support. :func:`cheapest_cell_h` returns the quantile of h
(of QUANTILES) with the smallest sum over the particles of cells_i + candidates_i (a cell lookup
weighted as one candidate). The pairs summed do not depend on the cell, only the order of the
candidates. The global step keeps the median (ForceModel.CELL_QUANTILE).

Measured (docs/timesteps.md, "Neighbour reach"): on the Evrard collapse the best fixed quantile
was 0.25 (to t = 0.9, two threads, reach h_max: 25.6 s against 42.1 s with the 2 % quantile used
before), because the collapse spreads h over a factor 17 and the fixed 2 % quantile put most
particles in levels 3 and 4; with the marks the model's cell took the collapse to t = 1.2 in
74.2 s against 80.2 s with the median.
"""

from __future__ import annotations

import numpy as np

#: the quantiles of h tried for the cell
QUANTILES = (0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5)


def query_cost(
    h: np.ndarray,
    h_cell: float,
    levels: int,
    factor: float,
    eta: float,
    support: float,
    dimension: int,
    reach: np.ndarray | None = None,
):
    """The modelled cost of every particle's first query (module docstring) with cells of
    support ``h_cell``: the sum over the particles of cells + candidates. ``reach``: each
    particle's reach (the marks'), in place of h_max."""
    h = np.asarray(h, dtype=np.float64)
    h_max = float(np.max(h))
    caps = h_cell * factor ** np.arange(levels, dtype=np.float64)
    caps[-1] = max(h_max, caps[-1])  # the top level is open-ended: it reaches h_max
    level = np.minimum(np.searchsorted(caps, h, side="left"), levels - 1)
    reach = h_max if reach is None else np.asarray(reach, dtype=np.float64)
    radius = np.minimum(reach, caps[level])
    cells = (2.0 * radius / h_cell + 1.0) ** dimension
    candidates = cells * (support * h_cell * eta / h) ** dimension
    return float(np.sum(cells + candidates))


def cheapest_cell_h(
    h: np.ndarray, levels: int, factor: float, eta: float, support: float, dimension: int, reach=None
) -> float:
    """The quantile of ``h`` (of QUANTILES) whose cell gives the smallest :func:`query_cost`."""
    h = np.asarray(h, dtype=np.float64)
    options = [float(q) for q in np.quantile(h, QUANTILES)]
    costs = [query_cost(h, c, levels, factor, eta, support, dimension, reach) for c in options]
    return options[int(np.argmin(costs))]
