"""Comparison of the spherical 3-D verification scenes with their references (scene section
``verification``): the Sedov-Taylor blast against its exact solution (exact/sedov.py), Evrard's
collapse against the 1-D Lagrangian solution (exact/spherical_lagrangian.py)."""

from __future__ import annotations

import numpy as np

from warpsph.config.params import Params
from warpsph.verify.exact.sedov import SedovSolution
from warpsph.verify.exact.spherical_lagrangian import evrard_sphere

#: radial bins per shock radius for the binned Sedov profile (shock position and peak)
SEDOV_BINS_PER_RADIUS = 100


def _peak(centres: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """Position and height of the maximum of a binned profile, refined by the parabola through
    the largest bin and its two neighbours (the vertex of the three-point fit)."""
    k = int(np.nanargmax(values))
    if 0 < k < len(values) - 1 and np.all(np.isfinite(values[k - 1 : k + 2])):
        y0, y1, y2 = values[k - 1 : k + 2]
        curvature = y0 - 2.0 * y1 + y2
        if curvature < 0.0:
            shift = 0.5 * (y0 - y2) / curvature  # in bins, within (-1/2, 1/2) for a local maximum
            step = centres[1] - centres[0]
            return float(centres[k] + shift * step), float(y1 - 0.25 * (y0 - y2) * shift)
    return float(centres[k]), float(values[k])


def kinetic_energy_radius(r: np.ndarray, mass: np.ndarray, speed2: np.ndarray) -> float:
    """<r>_K = sum m v^2 r / sum m v^2, the kinetic-energy-weighted mean radius."""
    weight = mass * speed2
    return float(np.sum(weight * r) / np.sum(weight))


def kinetic_energy_split(positions: np.ndarray, velocities: np.ndarray, masses: np.ndarray, edges: np.ndarray) -> dict:
    """The kinetic energy of the particles within the radial bins ``edges``, split into that of
    the mean radial flow (each bin's mass-weighted mean v_r: 1/2 sum_b M_b <v_r>_b^2), of the
    radial scatter about it (1/2 sum m v_r^2 less the former) and of the tangential motion
    (1/2 sum m |v - v_r r_hat|^2). A spherical flow has only the first."""
    r = np.linalg.norm(positions, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        v_r = np.where(r > 0.0, np.sum(velocities * positions, axis=1) / r, 0.0)
    inside = (r >= edges[0]) & (r < edges[-1])
    r, v_r, m = r[inside], v_r[inside], masses[inside]
    speed2 = np.sum(velocities[inside] ** 2, axis=1)
    bin_mass, _ = np.histogram(r, edges, weights=m)
    bin_momentum, _ = np.histogram(r, edges, weights=m * v_r)
    filled = bin_mass > 0.0
    mean_flow = 0.5 * float(np.sum(bin_momentum[filled] ** 2 / bin_mass[filled]))
    radial = 0.5 * float(np.sum(m * v_r * v_r))
    return {
        "mean_radial_flow": mean_flow,
        "radial_scatter": radial - mean_flow,
        "tangential": 0.5 * float(np.sum(m * speed2)) - radial,
    }


def exact_kinetic_energy(solution: SedovSolution, t: float, points: int = 20001) -> tuple[float, float]:
    """The exact solution's kinetic energy, 2 pi int rho v^2 r^2 dr, and its <r>_K / R_s =
    int rho v^2 r^3 dr / (R_s int rho v^2 r^2 dr) (trapezoids on ``points`` radii)."""
    R = solution.shock_radius(t)
    r = np.linspace(0.0, R, points)[1:]
    exact = solution.profiles(r, t)
    weight = exact["density"] * exact["velocity"] ** 2 * r * r
    integral = np.trapezoid(weight, r)
    return float(2.0 * np.pi * integral), float(np.trapezoid(weight * r, r) / integral / R)


def sedov_errors(params: Params, final: dict, t: float) -> dict:
    """Shock radius, the radius and height of the binned density's peak, and particle-mean L1
    errors of rho, v_r, p over the radii window x R_s (exact), all against the exact solution at
    time t.

    The shock radius is the kinetic-energy-weighted mean radius <r>_K of the particles within
    1.5 R_s, divided by the exact solution's <r>_K / R_s (0.9333 for gamma 5/3): the kinetic
    energy sits in the shell behind the shock, and smoothing it over +-h moves the weighted mean
    only in second order, where the peak of a smoothed density falls about h inside the shock
    (reported as peak_radius)."""
    init = params.initial
    gamma = params.gas.gamma
    solution = SedovSolution(gamma, init.energy, init.density)
    x = final["positions"]
    r = np.linalg.norm(x, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        v_r = np.where(r > 0.0, np.sum(final["velocities"] * x, axis=1) / r, 0.0)
    R = solution.shock_radius(t)
    lo, hi = params.verification.window
    inside = (r >= max(lo, 0.0) * R) & (r <= hi * R)
    exact = solution.profiles(r[inside], t)
    edges = np.linspace(0.0, 1.5 * R, int(1.5 * SEDOV_BINS_PER_RADIUS) + 1)
    counts, _ = np.histogram(r, edges)
    sums, _ = np.histogram(r, edges, weights=final["density"])
    with np.errstate(invalid="ignore", divide="ignore"):
        binned = np.where(counts > 0, sums / counts, np.nan)
    centres = 0.5 * (edges[1:] + edges[:-1])
    r_peak, rho_peak = _peak(centres, binned)
    near = r < 1.5 * R
    speed2 = np.sum(final["velocities"][near] ** 2, axis=1)
    kinetic_exact, radius_ratio = exact_kinetic_energy(solution, t)
    r_shock = kinetic_energy_radius(r[near], final["masses"][near], speed2) / radius_ratio
    return {
        "time": t,
        "particles_in_window": int(inside.sum()),
        "shock_radius": r_shock,
        "shock_radius_exact": R,
        "shock_radius_relative_error": r_shock / R - 1.0,
        "peak_radius": r_peak,
        "peak_density": rho_peak,
        "peak_density_exact": init.density * (gamma + 1.0) / (gamma - 1.0),
        "kinetic_energy": 0.5 * float(np.sum(final["masses"][near] * speed2)),
        "kinetic_energy_exact": kinetic_exact,
        "kinetic_energy_split": kinetic_energy_split(x, final["velocities"], final["masses"], edges),
        "l1_errors": {
            "density": float(np.mean(np.abs(final["density"][inside] - exact["density"]))),
            "radial_velocity": float(np.mean(np.abs(v_r[inside] - exact["velocity"]))),
            "pressure": float(np.mean(np.abs(final["pressure"][inside] - exact["pressure"]))),
        },
    }


def collapse_energies(params: Params, records: list) -> dict:
    """Kinetic, thermal, potential and total energy at every output against the 1-D Lagrangian
    solution of the same sphere (``verification.shells`` shells), and the run's total-energy
    drift, all in units of |E_pot(0)| of the reference (2/3 G M^2 / R for Evrard's sphere)."""
    init = params.initial
    G = params.gravity.G
    reference = evrard_sphere(
        params.verification.shells, init.mass, init.radius, G, init.thermal_energy, params.gas.gamma
    )
    scale = abs(reference.energies()["potential"])
    rows = []
    for rec in records:
        reference.run(rec["time"])
        ref = reference.energies()
        rows.append(
            {
                "time": rec["time"],
                "kinetic": rec["kinetic_energy"],
                "kinetic_reference": ref["kinetic"],
                "thermal": rec["thermal_energy"],
                "thermal_reference": ref["thermal"],
                "potential": rec["gravitational_energy"],
                "potential_reference": ref["potential"],
                "total": rec["total_energy"],
                "total_reference": ref["total"],
            }
        )
    totals = np.array([row["total"] for row in rows])
    return {
        "energy_scale": scale,
        "total_energy_drift": float(np.max(np.abs(totals - totals[0])) / scale),
        "reference_total_energy_drift": float(
            np.max(np.abs(np.array([row["total_reference"] for row in rows]) - rows[0]["total_reference"])) / scale
        ),
        "energies": rows,
    }
