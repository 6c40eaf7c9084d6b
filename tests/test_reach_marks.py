"""The neighbour reach of individual time steps (kernels/pairs/reach_marks.py).

The force pass of an active particle i queries out to support reach_i, so reach_i must be at
least h_j for every j whose support contains x_i: the active particles' density passes mark
those j's targets, and the inactive particles mark theirs in a pass of their own. Checked here
against a brute-force search at every substep of a collision of two bare polytropes (h spreads
over a factor of about 5, so the outer particles, of large h and long steps, sit inactive next
to active ones), and by the state: runs with the marks and with the reach h_max are the same
bit for bit (the same pairs in the same order).
"""

import numpy as np
import pytest
from conftest import SCENES
from scipy.spatial import cKDTree

import warpsph
from warpsph.model.force_model import ForceModel
from warpsph.run import Simulation

SUPPORT = 2.0  # the cubic spline's support radius / h


def collision(n: int = 700):
    """2 x n particles (above ForceModel.LEVELS_ABOVE: the reach and h levels are on), bare
    polytropes (no relaxation), individual time steps."""
    body = {"particles": n}
    return warpsph.load_scene(
        SCENES / "collision.yaml",
        {
            "initial.bodies": [body, body],
            "initial.relax.dynamical_times": 0.0,
            "initial.relax.max_dynamical_times": 0.0,
            "initial.relax.cache": False,
            "integrator.timesteps": "individual",
            "output.vtk": False,
            "output.snapshots": False,
        },
    )


def blocks_of(sim, blocks: int):
    integ = sim.integrator
    integ.start()
    for _ in range(blocks):
        integ.step(integ.dt_next)
    return integ


def test_every_active_particle_reaches_every_support_that_contains_it(monkeypatch):
    """At every substep with inactive particles: for each active i, reach_i >= max h_j over
    every j with r_ij < support h_j (cKDTree over all particles at the substep's positions and
    h), and for each inactive particle (a pairwise kick's halo) reach_j >= max h_k over the
    active k with r_jk < support h_k. The substeps must include active particles that only the
    inactive particles' marks cover (a larger-h inactive neighbour beyond every active one's
    support), or the inactive pass would not be tested, and inactive particles inside a larger
    active support; and the reach must be as tight as the brute force's and below h_max for most
    (else the bound would hold trivially)."""
    monkeypatch.setenv("WARPSPH_NO_GRAPHS", "1")  # every launch runs, so the hook sees each substep
    seen = []
    original = ForceModel._reach_launches

    def hooked(self, Y, marked=True):
        original(self, Y, marked)
        active = self.state.active.numpy() != 0.0
        if marked and 0 < active.sum() < active.size:
            seen.append(
                (
                    self.state.points.numpy().astype(np.float64),
                    self.state.smoothing_length.numpy().astype(np.float64),
                    active,
                    self.fields.reach.numpy().astype(np.float64),
                )
            )

    monkeypatch.setattr(ForceModel, "_reach_launches", hooked)
    sim = Simulation(collision())
    blocks_of(sim, 3)
    assert len(seen) >= 3, "the blocks had too few substeps with inactive particles"
    only_inactive_covers = tighter_than_h_max = halo_needs_marks = 0
    for x, h, active, reach in seen:
        tree = cKDTree(x)
        needed = h.copy()  # reach_i >= h_i (its own support)
        from_active = h.copy()  # what the active particles' marks alone give
        for j, near in enumerate(tree.query_ball_point(x, r=SUPPORT * h)):
            near = np.asarray(near, dtype=np.int64)
            np.maximum.at(needed, near, h[j])
            if active[j]:
                np.maximum.at(from_active, near, h[j])
        i = np.flatnonzero(active)
        # float32 rounding cannot enter: the state is float64, and the marks copy h exactly
        assert np.all(reach[i] >= needed[i]), "an active particle's reach misses a support containing it"
        only_inactive_covers += int(np.sum(needed[i] > from_active[i]))
        # as tight as the brute force: the marks are the h of the supports that contain x_i (the
        # last Newton trial of an active particle can leave its mark a relative 1e-5 above its h)
        assert np.mean(reach[i] <= needed[i] * (1.0 + 1e-3)) > 0.99
        tighter_than_h_max += int(np.sum(reach[i] < 0.99 * h.max()))
        # an inactive particle exchanges pair kicks with the active ones that pair with it
        # (hydro_kicks: pairwise, its "halo"): its reach must cover every active support that
        # contains it, which the active particles' density passes marked
        k = np.flatnonzero(~active)
        assert np.all(reach[k] >= from_active[k]), "an inactive particle's reach misses an active support"
        halo_needs_marks += int(np.sum(from_active[k] > h[k]))
    assert halo_needs_marks > 0, "no inactive particle lay in a larger active support"
    assert only_inactive_covers > 0, "no active particle needed an inactive particle's mark"
    assert tighter_than_h_max > 0.5 * sum(int(a.sum()) for _, _, a, _ in seen)


@pytest.mark.parametrize("gravity, kicks", [("direct", "particle"), ("tree", "particle"), ("direct", "pairwise")])
def test_the_marks_change_no_bit_of_the_state(monkeypatch, gravity, kicks):
    """Two blocks with the reach from the marks and with the reach h_max (ForceModel.
    INDIVIDUAL_MARKS off): the force pass takes the same pairs in the same order (a smaller query
    box keeps the order of the cells it shares with a larger one), so the states, bins and
    substeps are identical. With pairwise kicks the kick pass queries out to the same reach
    (its inactive halo particles' reach is checked against brute force in the test above). Both
    runs take the grid cell of the 25 % quantile of h (the cost model would choose different
    cells for the two reaches, and another cell orders the candidates differently:
    tests/test_grid_cell.py). (Where a query box is wider than the grid,
    Warp visits each cell once from the box's start, and the order can differ: with 2 x 600
    particles the box of support h_max spans 8 cells of a grid 7 deep, and 7 of the 1200 rows
    then differ by 1e-15. The grid here is deeper than that box.)"""
    from warpsph.model import force_model

    monkeypatch.setattr(force_model, "cheapest_cell_h", lambda h, *args: float(np.quantile(h, 0.25)))
    out = {}
    for marks in (True, False):
        monkeypatch.setattr(ForceModel, "INDIVIDUAL_MARKS", marks)
        scene = collision(1000)
        scene["gravity"]["method"] = gravity
        scene["integrator"]["hydro_kicks"] = kicks
        sim = Simulation(scene)
        assert sim.model.scheme.marks is marks
        integ = blocks_of(sim, 2)
        out[marks] = (sim.state.Y.numpy().copy(), integ.time_bin.numpy().copy(), integ.substeps)
        # the grid is deeper than the box of support h_max on every axis (docstring)
        grid, h_max = sim.model.grid, float(sim.state.smoothing_length.numpy().max())
        assert min(grid.dims) >= 2.0 * SUPPORT * h_max / grid.cell_size + 1.0
    assert out[True][2] == out[False][2] and out[True][2] > 2  # several bins in use
    np.testing.assert_array_equal(out[True][1], out[False][1])
    np.testing.assert_array_equal(out[True][0], out[False][0])


def test_the_density_list_holds_the_first_trials_candidates_and_changes_no_bit(monkeypatch):
    """The density pass's list (kernels/pairs/density.py, scheme.density_list): after each
    substep's density pass, row i of the pair list holds exactly the j within
    DENSITY_LIST_MARGIN x support x h_i of the first Newton trial (the predicted h_i), checked
    against a cKDTree search for every active i whose row did not overflow; for most active
    particles the solved h lies inside that radius, so their later trials walk the list; and
    three blocks with and without the list (ForceModel.DENSITY_LISTS) give the same state, bins
    and h bit for bit (the walk takes the grid's pairs in the grid's order)."""
    from warpsph.config.scheme import DENSITY_LIST_MARGIN

    monkeypatch.setenv("WARPSPH_NO_GRAPHS", "1")  # every launch runs, so the hooks see each substep
    seen, h_first = [], {}
    rhs, after = ForceModel.rhs, ForceModel._after_density

    def hooked_rhs(self, Y, F, **kwargs):
        h_first[id(self)] = self.state.smoothing_length.numpy().astype(np.float64)  # the first trial's h
        return rhs(self, Y, F, **kwargs)

    def hooked_after(self, Y, marked=True):
        active = self.state.active.numpy() != 0.0
        h0 = h_first.pop(id(self), None)
        if self.scheme.density_list and h0 is not None and active.any():
            seen.append(
                (
                    self.state.points.numpy().astype(np.float64),
                    h0,
                    self.state.smoothing_length.numpy().astype(np.float64),
                    active,
                    self.fields.pair_list.numpy().copy(),
                )
            )
        after(self, Y, marked)

    out = {}
    for on in (False, True):
        monkeypatch.setattr(ForceModel, "DENSITY_LISTS", on)
        if on:
            monkeypatch.setattr(ForceModel, "rhs", hooked_rhs)
            monkeypatch.setattr(ForceModel, "_after_density", hooked_after)
        sim = Simulation(collision(1000))
        assert (sim.model.scheme.density_list > 0) is on
        integ = blocks_of(sim, 3)
        out[on] = (sim.state.Y.numpy().copy(), integ.time_bin.numpy().copy(), sim.state.smoothing_length.numpy().copy())
    for a, b in zip(out[True], out[False]):
        np.testing.assert_array_equal(a, b)

    assert len(seen) >= 5
    capacity = sim.model.scheme.density_list
    checked = walkable = evaluated = 0
    for x, h0, h, active, rows in seen:
        tree = cKDTree(x)
        radius = SUPPORT * h0 * DENSITY_LIST_MARGIN
        for i in np.flatnonzero(active):
            near = np.asarray(tree.query_ball_point(x[i], r=radius[i] * (1.0 + 1e-12)), dtype=np.int64)
            r2 = np.sum((x[i] - x[near]) ** 2, axis=1)
            inside = near[r2 < radius[i] ** 2 * (1.0 - 1e-12)]  # clear of the boundary's last bit
            evaluated += 1
            if near.size > capacity:
                continue
            listed = set(rows[i, : near.size].tolist()) if near.size == inside.size else None
            if listed is not None:
                assert listed == set(inside.tolist()), f"row {i} is not the first trial's candidates"
                checked += 1
            walkable += int(SUPPORT * h[i] <= radius[i])
    assert checked > 0.9 * evaluated, (checked, evaluated)
    assert walkable > 0.9 * evaluated, (walkable, evaluated)


def test_the_density_list_changes_no_bit_of_global_steps(monkeypatch):
    """Global steps list too (adaptive h, 3-D): four steps of the 2 x 1000 collision with and
    without the density list give the same state and h bit for bit, and the list's rows were
    written (the first trial listed every particle's candidates). tests/reference_cases.py
    --check --long compares every shipped kind of run with the stored results bit for bit."""
    out = {}
    for on in (True, False):
        monkeypatch.setattr(ForceModel, "DENSITY_LISTS", on)
        scene = collision(1000)
        scene["integrator"]["timesteps"] = "global"
        sim = Simulation(scene)
        assert (sim.model.scheme.density_list > 0) is on and not sim.model.scheme.pair_list
        integ = sim.integrator
        integ.start()
        for _ in range(4):
            integ.step(integ.dt_next)
        out[on] = (sim.state.Y.numpy().copy(), sim.state.smoothing_length.numpy().copy())
        if on:  # each row starts with a particle's first neighbours, never all zero
            rows = sim.model.fields.pair_list.numpy()
            assert np.all(rows.max(axis=1) > 0)
    for a, b in zip(out[True], out[False]):
        np.testing.assert_array_equal(a, b)
