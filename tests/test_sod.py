"""Sod's shock tube, both scenes, against the exact Riemann solution (warpsph.verify.exact.riemann)."""

import numpy as np
import pytest
from conftest import SCENES

import warpsph
from warpsph.config.params import Params
from warpsph.verify.riemann_errors import exact_solution

# The report's scheme on the lab tube (h = 0.01, 400 particles, RK45 or RK4 at dt = 0.005) gives
# these particle-mean L1 errors on |x| < 0.4; a correct implementation of the same equations
# lands within 10 % (integrator tolerance and step placement change the third digit).
REPORT_L1 = {"density": 0.0125, "velocity": 0.017, "pressure": 0.015}


@pytest.fixture(scope="module")
def lab_rk45():
    return warpsph.run(warpsph.load_scene(SCENES / "sod.yaml"))


@pytest.fixture(scope="module")
def classic():
    return warpsph.run(warpsph.load_scene(SCENES / "sod_classic.yaml"))


def test_lab_tube_rk45_matches_report(lab_rk45):
    errors = lab_rk45.summary["l1_errors"]
    for q, ref in REPORT_L1.items():
        assert abs(errors[q] - ref) <= 0.1 * ref, (q, errors[q])


def test_lab_tube_rk4_fixed_step_matches_report():
    """The report's fixed step, 4.3x the Courant limit at t = 0: allowed on request, and said."""
    from warpsph.run import UnstableTimeStepWarning

    scene = warpsph.load_scene(
        SCENES / "sod.yaml", {"integrator.method": "rk4", "integrator.dt": 0.005, "integrator.allow_unstable_dt": True}
    )
    with pytest.warns(UnstableTimeStepWarning, match="exceeds the Courant limit"):
        errors = warpsph.run(scene).summary["l1_errors"]
    for q, ref in REPORT_L1.items():
        assert abs(errors[q] - ref) <= 0.1 * ref, (q, errors[q])


def plateau(result, scene, side):
    """Particles of the star region on one side of the contact, at least 4h (two kernel supports)
    from every wave front, where SPH smearing of the fronts does not reach."""
    sol = exact_solution(Params.from_scene(scene))
    speeds = sol.wave_speeds()
    t, h = result.summary["t_end"], scene["hydro"]["smoothing"]["length"]
    x = result.final["positions"][:, 0]
    if side == "left":
        lo, hi = speeds["left_tail"] * t + 4 * h, sol.u_star * t - 4 * h
    else:
        lo, hi = sol.u_star * t + 4 * h, speeds["right_shock"] * t - 4 * h
    sel = (x > lo) & (x < hi)
    assert sel.sum() >= 15
    return sol, sel


@pytest.mark.parametrize("name", ["lab", "classic"])
@pytest.mark.parametrize("side", ["left", "right"])
def test_star_plateaus_match_exact_states(name, side, lab_rk45, classic):
    """The conservative SPH equations satisfy the Rankine-Hugoniot jumps, so inside the star
    plateaus only the post-shock ringing remains: p, u and rho agree with p*, u* and rho*_L/R
    to 2 % (ringing of alpha = beta = 1 viscosity is ~1 %)."""
    result = lab_rk45 if name == "lab" else classic
    scene = warpsph.load_scene(SCENES / ("sod.yaml" if name == "lab" else "sod_classic.yaml"))
    sol, sel = plateau(result, scene, side)
    f = result.final
    rho_star = sol.rho_star_left if side == "left" else sol.rho_star_right
    assert np.mean(f["pressure"][sel]) == pytest.approx(sol.p_star, rel=0.02)
    assert np.mean(f["velocities"][sel, 0]) == pytest.approx(sol.u_star, rel=0.02)
    assert np.mean(f["density"][sel]) == pytest.approx(rho_star, rel=0.02)


# Classic Sod with the same scheme (800 particles, h = 0.01, right-hand spacing 0.00675 as in the
# lab tube): measured L1 at t = 0.2 on |x| < 0.4 with `python -m warpsph scenes/sod_classic.yaml`.
# Like the report's figures above, these are pinned with a 10 % margin.
CLASSIC_L1 = {"density": 0.0128, "velocity": 0.0182, "pressure": 0.0159}


def test_classic_sod_matches_measured_errors(classic):
    errors = classic.summary["l1_errors"]
    for q, ref in CLASSIC_L1.items():
        assert abs(errors[q] - ref) <= 0.1 * ref, (q, errors[q])


def test_classic_sod_converges_with_resolution(classic):
    """Halving h (and the spacing) must reduce L1(rho): smeared discontinuities give L1 ~ h, the
    free-end rarefactions entering the window add a resolution-independent part, so the drop is
    less than 2x; we require at least 20 % (measured: 32 %)."""
    fine = warpsph.load_scene(SCENES / "sod_classic.yaml", {"initial.particles": 1600, "hydro.smoothing.length": 0.005})
    coarse_l1 = classic.summary["l1_errors"]["density"]
    fine_l1 = warpsph.run(fine).summary["l1_errors"]["density"]
    assert fine_l1 < 0.8 * coarse_l1, (coarse_l1, fine_l1)
