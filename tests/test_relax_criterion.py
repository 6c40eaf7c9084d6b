"""The relaxation's stop rule: settles on quiet kinetic energy and r90, respects its floor and cap."""

import numpy as np
import pytest

from warpsph.config.params import Params
from warpsph.initial.relax_criterion import SettleCriterion


def feed(criterion, rows):
    """rows of (E_kin, r90) at t = 1, 2, ... t_dyn; the verdicts until the first stop."""
    verdicts = []
    for k, (kinetic, r90) in enumerate(rows, start=1):
        verdicts.append(criterion.update(float(k), kinetic, r90))
        if verdicts[-1].stop:
            break
    return verdicts


def test_a_growing_planet_is_not_settled_until_r90_stays_put():
    # r90 grows 1 % per t_dyn up to t = 7 (the lab file's expansion), then holds to 1e-4
    r90 = [1.01**k for k in range(7)] + [1.01**6 * (1 + 1e-4 * k) for k in range(1, 10)]
    c = SettleCriterion(min_dynamical_times=3, max_dynamical_times=30, kinetic_tolerance=3e-5, r90_tolerance=2e-3)
    verdicts = feed(c, [(1e-6, r) for r in r90])
    # over two t_dyn: at t = 8 r90 still changed 0.5 % per t_dyn (since t = 6); at t = 9 1e-4 stops it
    assert [v.stop for v in verdicts] == [False] * 8 + [True]
    assert verdicts[-1].settled and verdicts[-1].reason.startswith("settled after 9 t_dyn")


def test_kinetic_energy_must_be_small_too():
    c = SettleCriterion(1, 30, 3e-5, 5e-3)
    rows = [(1e-3 / k**2, 1.0) for k in range(1, 20)]  # r90 constant; E_kin = 1e-3 / t^2
    verdicts = feed(c, rows)
    # 1e-3 / t^2 < 3e-5 first at t = 6 (2.8e-5); r90's two-t_dyn change is 0 from t = 3
    assert len(verdicts) == 6 and verdicts[-1].settled


def test_floor_and_cap():
    quiet = [(0.0, 1.0)] * 40
    assert len(feed(SettleCriterion(5, 30, 3e-5, 5e-3), quiet)) == 5  # never before the floor
    loud = [(1.0, 1.0 + 0.1 * k) for k in range(40)]
    verdicts = feed(SettleCriterion(5, 12, 3e-5, 5e-3), loud)
    assert len(verdicts) == 12 and not verdicts[-1].settled
    assert "not settled after 12 t_dyn" in verdicts[-1].reason


def test_relaxation_stops_on_the_verdict_at_a_whole_dynamical_time(tmp_path):
    """relax_body asks the rule after every whole t_dyn and stops where it says."""
    from conftest import SCENES

    from warpsph.config.scene import load_scene
    from warpsph.initial import planets as P
    from warpsph.initial.relax import relax_body

    scene = load_scene(SCENES / "planet.yaml", {"initial.bodies": [{"particles": 100}], "initial.relax.cache": False})
    body = P.load_body(Params.from_scene(scene), 0)
    u = P._body_units(body, scene["gravity"]["G"])
    particles = P._to_internal(body, u, Params.from_scene(scene).hydro.smoothing)
    entropy = P._entropy_internal(body, u)
    rule = SettleCriterion(1, 5, kinetic_tolerance=np.inf, r90_tolerance=np.inf)  # settled as soon as it can be
    _, report = relax_body(Params.from_scene(scene), particles, entropy, body.gamma_poly, 1.0, 0.0, 0.5, "cpu", rule)
    # the rule needs r90 two t_dyn back, so it can first stop at 3 t_dyn, before its cap of 5
    assert report.verdict.settled and report.dynamical_times == pytest.approx(3.0, abs=1e-9)
    assert [row[0] for row in rule.history] == [1.0, 2.0, 3.0]
