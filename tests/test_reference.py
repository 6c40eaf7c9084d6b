"""Results of the shipped scenes pinned against the stored reference (tests/data/reference_results.npz,
made by tests/reference_cases.py from the code at commit ed2b14a).

Restructuring the code (kernel generation, the time loop, the force terms) must not change what a
scene computes. Each case is a real run of a scene file: sod.yaml (rk45, constant h) and
sod_best.yaml (periodic, adaptive h, viscosity switch, leapfrog) to their t_end; planet.yaml with
400 particles, relaxed (cache off) and run to 4000 s; the first 10 steps of collision.yaml (its
relaxation included). Where the floating-point operations are the same the results are bitwise
equal; the tolerance, 1e-12 of each field's largest magnitude, admits only a reordering of sums
(a few ulps per step, far below any physical error: the runs take at most a few hundred steps).
"""

import numpy as np
import pytest
from reference_cases import CASES, DATA, FIELDS, SCENES, relative_difference, run_case

STORED = dict(np.load(DATA))


@pytest.mark.parametrize("name", list(CASES))
def test_scene_matches_reference(name):
    result = run_case(name)
    assert int(result[f"{name}/steps"]) == int(STORED[f"{name}/steps"])
    for field in FIELDS:
        key = f"{name}/{field}"
        assert result[key].shape == STORED[key].shape, key
        assert relative_difference(result[key], STORED[key]) <= 1e-12, key
    # the energy change is already relative to the total energy: 1e-12 of it, absolute
    key = f"{name}/relative_energy_change"
    assert abs(float(result[key]) - float(STORED[key])) <= 1e-12, key
    key = f"{name}/merged_r50"
    assert abs(float(result[key]) - float(STORED[key])) <= 1e-12 * float(STORED[key]), key


def test_periodic_case_runs_the_per_axis_box_with_y_and_z_open():
    """sod_best is the pinned periodic case: its box (the tube and its mirror image) goes through
    the per-axis periodic code (scheme, neighbour struct, hash grid, wrap) with x periodic and y, z
    open, so test_scene_matches_reference above pins that, with y and z open, a periodic tube
    computes exactly what the x-only box of the reference commit did."""
    import warp as wp

    import warpsph
    from warpsph.run import Simulation
    from warpsph.terms import PeriodicBox

    file, overrides = CASES["sod_best"]
    scene = warpsph.load_scene(SCENES / file, overrides)
    lo, hi = scene["initial"]["x_range"]
    sim = Simulation(scene, "cpu")
    model = sim.model
    period = 2.0 * (hi - lo)
    assert model.scheme.period == (period, 0.0, 0.0) and model.scheme.box_lo == (lo, 0.0, 0.0)
    assert tuple(model.neighbour_struct().periods) == (period, 0.0, 0.0)
    boxes = [term for term in model.terms if isinstance(term, PeriodicBox)]
    assert len(boxes) == 1 and tuple(boxes[0].period) == (period, 0.0, 0.0)
    model.refit_grid()
    assert model.grid.dims[1:] == (1, 1) and model.grid.dims[0] * model.grid.cell_size == pytest.approx(
        period, rel=1e-12
    )
    # the wrap: a particle pushed one period and 0.1 beyond the box comes back along x only;
    # the open y and z of every particle, and every velocity and energy, keep their bits; x of a
    # particle inside the box is recomputed as x_lo + (x - x_lo), within an ulp of itself
    Y = sim.state.Y.numpy()
    Y[0, :3] = (lo + period + 0.1, 3.0, -2.0)
    moved = wp.array(Y, dtype=sim.state.scalar, device="cpu")
    boxes[0].end_of_step(moved, None)
    out = moved.numpy()
    assert out[0, 0] == pytest.approx(lo + 0.1, abs=1e-14) and (out[0, 1], out[0, 2]) == (3.0, -2.0)
    assert np.array_equal(out[1:, 1:], Y[1:, 1:])
    assert np.allclose(out[1:, 0], Y[1:, 0], rtol=0.0, atol=4e-16 * max(abs(lo), abs(lo + period)))
