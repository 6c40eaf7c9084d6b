"""Conserved quantities and structure of a state, computed on the host at output times."""

from __future__ import annotations

import numpy as np


def conserved(particles: dict, gravitational_energy: float | None = None) -> dict:
    """Energies [energy], linear momentum [mass length/time], angular momentum about the origin,
    centre of mass, from host arrays in one consistent unit system."""
    m = particles["masses"]
    x = particles["positions"]
    v = particles["velocities"]
    kinetic = 0.5 * float(np.sum(m * np.sum(v * v, axis=1)))
    thermal = float(np.sum(m * particles["internal_energy"]))
    momentum = np.sum(m[:, None] * v, axis=0)
    angular = np.sum(m[:, None] * np.cross(x, v), axis=0)
    total_mass = float(np.sum(m))
    com = np.sum(m[:, None] * x, axis=0) / total_mass
    out = {
        "kinetic_energy": kinetic,
        "thermal_energy": thermal,
        "gravitational_energy": 0.0 if gravitational_energy is None else float(gravitational_energy),
        "momentum_x": float(momentum[0]),
        "momentum_y": float(momentum[1]),
        "momentum_z": float(momentum[2]),
        "angular_momentum_x": float(angular[0]),
        "angular_momentum_y": float(angular[1]),
        "angular_momentum_z": float(angular[2]),
        "com_x": float(com[0]),
        "com_y": float(com[1]),
        "com_z": float(com[2]),
        "total_mass": total_mass,
    }
    out["total_energy"] = kinetic + thermal + out["gravitational_energy"]
    return out


def body_radii(particles: dict) -> dict:
    """Each body's centre of mass (centre_x/y/z), r50 and r90 (radii enclosing 50 % and 90 % of
    its mass, about that centre) and the central density (mean of the 1 % densest particles... of each body)."""
    out = {}
    body = particles.get("body")
    if body is None:
        return out
    for b in np.unique(body):
        sel = body == b
        m = particles["masses"][sel]
        x = particles["positions"][sel]
        com = np.sum(m[:, None] * x, axis=0) / np.sum(m)
        for axis, c in zip("xyz", com, strict=False):
            out[f"centre_{axis}_body{b}"] = float(c)
        r = np.linalg.norm(x - com, axis=1)
        order = np.argsort(r)
        cumulative = np.cumsum(m[order]) / np.sum(m)
        out[f"r50_body{b}"] = float(r[order][np.searchsorted(cumulative, 0.5)])
        out[f"r90_body{b}"] = float(r[order][np.searchsorted(cumulative, 0.9)])
        rho = np.sort(particles["density"][sel])[::-1]
        k = max(1, len(rho) // 100)
        out[f"central_density_body{b}"] = float(np.mean(rho[:k]))
    return out
