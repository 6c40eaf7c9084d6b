"""The hash-grid cell of individual time steps (warpsph/model/grid_cell.py).

Its cost model counts, for every particle's first query, the cells the query's box touches and
the particles in them; both are checked against counts made by brute force on a lattice. The
cell only orders the candidates: runs with different cells agree to summation round-off.
"""

import numpy as np
import pytest
from test_timesteps import planet

from warpsph.model.grid_cell import QUANTILES, cheapest_cell_h, query_cost

SUPPORT, ETA = 2.0, 1.2


def test_the_query_cost_counts_cells_and_candidates_as_brute_force_does():
    """One h everywhere, so every query reaches support h_max = support h: the model's cells per query,
    (2 r / h_cell + 1)^3, is the mean over random query centres of the cells a box of half-width
    support r touches; its candidates are the lattice points in those cells. Monte Carlo with
    4000 centres: the means are good to about 1 % (the counts vary by ~30 % between centres),
    so 3 % is three standard errors."""
    rng = np.random.default_rng(3)
    dx = 1.0
    h = ETA * dx  # h = eta (m / rho)^(1/3) on a unit lattice of unit masses
    for h_cell in (0.6 * h, 1.5 * h, 3.0 * h):
        cell = SUPPORT * h_cell
        radius = SUPPORT * h  # r_i = min(h_max, cap of its level) = h: one h everywhere
        centres = rng.uniform(0.0, 50.0, (4000, 3))
        lo = np.floor((centres - radius) / cell)
        hi = np.floor((centres + radius) / cell)
        cells = np.prod(hi - lo + 1, axis=1)
        # lattice points in the touched cells: per axis, the integers in [lo * cell, (hi + 1) * cell)
        per_axis = np.ceil((hi + 1) * cell / dx) - np.ceil(lo * cell / dx)
        candidates = np.prod(per_axis, axis=1)
        hs = np.full(100, h)
        modelled = query_cost(hs, h_cell, levels=5, factor=2.0, eta=ETA, support=SUPPORT, dimension=3) / hs.size
        assert modelled == pytest.approx(np.mean(cells) + np.mean(candidates), rel=0.03)


def test_the_model_ranks_cells_as_brute_force_counts_do():
    """Two gases, a dense one (jittered lattice, spacing 1, h = 1.2) and a rare one (spacing 4, h = 4.8),
    far apart: each particle's first query goes out to support min(h_max, cap of its level),
    and for three cells (h_cell 1.2, 2.4, 4.8, i.e. the dense gas in level 0 and the rare one in
    level 2, 1 or 0) the cells and lattice points those queries touch are counted by brute
    force around 400 interior particles. The model's totals agree to 5 % (the Monte Carlo
    error of the sampled centres, about 1.5 %, three times over) and rank the cells the same."""
    rng = np.random.default_rng(5)
    gases = []
    for spacing, origin in ((1.0, 0.0), (4.0, 1000.0)):
        axis = origin + spacing * np.arange(48)
        points = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
        points += rng.uniform(-0.5 * spacing, 0.5 * spacing, points.shape)  # jittered: no aliasing with the cells
        # query centres 20+ spacings inside: every touched cell (at most 19.2 from a centre) is in the lattice
        inner = origin + spacing * rng.uniform(20.0, 28.0, (200, 3))
        gases.append((ETA * spacing, points, inner))
    h_all = np.concatenate([np.full(len(inner), h) for h, _, inner in gases])
    h_max = float(h_all.max())
    brute, modelled = [], []
    for h_cell in (1.2, 2.4, 4.8):
        cell = SUPPORT * h_cell
        caps = h_cell * 2.0 ** np.arange(5)
        total = 0.0
        for h, points, inner in gases:
            level = min(int(np.searchsorted(caps, h, side="left")), 4)
            radius = SUPPORT * min(h_max, caps[level] if level < 4 else h_max)
            lo = np.floor((inner - radius) / cell)
            hi = np.floor((inner + radius) / cell)
            cells = np.prod(hi - lo + 1, axis=1)
            point_cells = np.floor(points / cell)
            inside = sum(
                int(
                    np.sum(
                        np.all(
                            (point_cells[None] >= lo[k : k + 20, None]) & (point_cells[None] <= hi[k : k + 20, None]),
                            axis=2,
                        )
                    )
                )
                for k in range(0, len(inner), 20)
            )
            total += float(np.sum(cells) + inside)
        brute.append(total)
        modelled.append(query_cost(h_all, h_cell, levels=5, factor=2.0, eta=ETA, support=SUPPORT, dimension=3))
    assert np.allclose(modelled, brute, rtol=0.05), (modelled, brute)
    assert np.argsort(modelled).tolist() == np.argsort(brute).tolist()


def test_the_cheapest_cell_is_the_quantile_of_least_modelled_cost():
    """A collapsed core's spread of h (a factor 20, log-uniform): the chosen cell is one of the
    quantiles and the one of least cost, and it costs well under the 2 % quantile's (the cell
    individual steps used before)."""
    rng = np.random.default_rng(4)
    wide = np.exp(rng.uniform(np.log(0.01), np.log(0.2), 5000))
    args = dict(levels=5, factor=2.0, eta=ETA, support=SUPPORT, dimension=3)
    options = np.quantile(wide, QUANTILES)
    chosen = cheapest_cell_h(wide, **args)
    assert np.any(np.isclose(options, chosen, rtol=0, atol=0))
    costs = [query_cost(wide, float(c), **args) for c in options]
    assert query_cost(wide, chosen, **args) == min(costs)
    assert min(costs) < 0.3 * costs[0]


def _blocks(monkeypatch, quantile, blocks=2):
    """Two blocks of an unrelaxed 1000-particle planet with individual steps and a hot centre (so
    that several bins and wake-ups occur), the grid cell forced to ``quantile`` of h (None: the
    cost model's)."""
    import warpsph.model.force_model as force_model
    from warpsph.run import Simulation

    if quantile is not None:
        monkeypatch.setattr(force_model, "cheapest_cell_h", lambda h, *a: float(np.quantile(h, quantile)))
    sim = Simulation(
        planet(
            **{
                "integrator.timesteps": "individual",
                "initial.bodies": [{"particles": 1000}],
                "initial.relax.dynamical_times": 0.0,
                "initial.relax.max_dynamical_times": 0.0,
            }
        )
    )
    st, integ = sim.state, sim.integrator
    assert sim.model.scheme.levels > 0  # the h levels (and so this cell) are in use
    Y = st.Y.numpy()
    r = np.linalg.norm(Y[:, :3] - np.average(Y[:, :3], axis=0, weights=st.mass.numpy()), axis=1)
    Y[r < np.quantile(r, 0.05), 6] *= 30.0
    st.Y.assign(Y)
    integ.start()
    for _ in range(blocks):
        integ.step(integ.dt_next)
    return st.Y.numpy(), integ.time_bin.numpy(), sim.model.grid.cell_size, integ.substeps


def test_the_cell_changes_only_the_summation_order(monkeypatch):
    """The cost model's cell, the 2 % and the 50 % quantile of h: three different cells, the
    same pairs. Y after two blocks (47 substeps) agrees to 1e-13 of each column's scale (the
    candidates come in another order, so the sums differ by float64 round-off: 8.5e-16 was
    measured), the bins and substep counts exactly."""
    runs = {}
    for quantile in (None, 0.02, 0.5):
        runs[quantile] = _blocks(monkeypatch, quantile)
        monkeypatch.undo()
    cells = {q: r[2] for q, r in runs.items()}
    assert len(set(cells.values())) == 3, cells
    Y0, bins0, _, substeps0 = runs[None]
    assert substeps0 > 4 and len(np.unique(bins0)) > 1
    for quantile in (0.02, 0.5):
        Y, bins, _, substeps = runs[quantile]
        assert substeps == substeps0
        assert np.array_equal(bins, bins0)
        scale = np.max(np.abs(Y0), axis=0)
        assert np.all(np.abs(Y - Y0) <= 1e-13 * scale), np.max(np.abs(Y - Y0) / scale)
