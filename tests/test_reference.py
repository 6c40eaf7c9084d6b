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

from reference_cases import CASES, DATA, FIELDS, relative_difference, run_case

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
