"""Dense-pair numpy baseline for the lab shock tube (the originating report's approach).

A faithful reimplementation of what the student report did for Sod's shock tube: every pair
(i, j) is evaluated with N x N numpy arrays (no neighbour search), the equations are those of
docs/physics.md

    kernel        cubic spline, 1-D, alpha_1 = 1/h                         (1)-(2)
    density       rho_i = sum_j m_j W_ij (self-pair included)              (6)
    EOS           p = (gamma - 1) rho e                                     (7)
    momentum      dv_i/dt = -sum_j m_j (P_i + P_j + Pi_ij) grad_i W_ij      (9)
    viscosity     Monaghan, alpha = beta = 1, phi = 0.1 h,
                  c = sqrt((gamma - 1) e)  (the lab's form of (13))        (10)-(13)
    energy        de_i/dt = 1/2 sum_j m_j (P_i + P_j + Pi_ij) v_ij grad_i W_ij  (14)

with P = p / rho**2, and the whole state y = [x, v, e] handed to
``scipy.integrate.solve_ivp(method="RK45")`` with scipy's default tolerances
(rtol = 1e-3, atol = 1e-6) and ``t_eval`` every 0.005 up to t = 0.2, as the report did.

To keep memory bounded for large N the pair arrays are built in blocks of rows
(at most ``_MAX_BLOCK_ELEMS`` pair entries at a time); for N <= 2048 a block is the whole
N x N matrix, i.e. exactly the report's dense evaluation.  Each RHS evaluation makes two
passes over the pairs: one for the density, one for the forces.

Usage::

    python benchmarks/baseline_numpy.py 400            # N = 400, h = 0.01
    python benchmarks/baseline_numpy.py 1600           # h = 0.01 * 400 / N = 0.0025
    python benchmarks/baseline_numpy.py 6400 --rhs-only 3   # time 3 RHS calls, no integration

Importing this module has no side effects; tests of the fast code may use ``rhs_dense`` and
``lab_tube_initial`` as a brute-force reference.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

GAMMA = 1.4

# Lab tube (Liu & Liu 2003) states: density, pressure, specific internal energy.
LEFT_STATE = (1.0, 1.0, 2.5)
RIGHT_STATE = (0.25, 0.1795, 1.795)
X_MIN, X_MAX = -0.6, 0.6

# Largest number of (i, j) pair entries held per temporary array (float64: 32 MiB each).
_MAX_BLOCK_ELEMS = 1 << 22


def lab_tube_initial(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Initial positions, velocities, specific internal energies and particle mass.

    x in [-0.6, 0.6], total mass 0.75, equal masses m = 0.75 / n; n_L = round(0.8 n)
    particles on the left at x = -0.6 + k m / 1.0 (k = 0..n_L-1), n_R = n - n_L on the right
    at x = k m / 0.25 (k = 1..n_R).  For n = 400: 320 left spaced 0.001875, 80 right spaced
    0.0075, m = 0.001875.
    """
    n = int(n)
    if n < 2:
        raise ValueError("need at least 2 particles")
    rho_l, _, e_l = LEFT_STATE
    rho_r, _, e_r = RIGHT_STATE
    total_mass = rho_l * (0.0 - X_MIN) + rho_r * (X_MAX - 0.0)  # 0.75
    m = total_mass / n
    n_left = int(round(0.8 * n))
    n_right = n - n_left
    dx_left = m / rho_l
    dx_right = m / rho_r
    x_left = X_MIN + np.arange(n_left) * dx_left
    x_right = np.arange(1, n_right + 1) * dx_right
    x = np.concatenate([x_left, x_right])
    v = np.zeros(n)
    e = np.concatenate([np.full(n_left, e_l), np.full(n_right, e_r)])
    return x, v, e, float(m)


def _row_blocks(n: int):
    step = max(1, _MAX_BLOCK_ELEMS // max(n, 1))
    for start in range(0, n, step):
        yield slice(start, min(n, start + step))


def _density(x: np.ndarray, mj: np.ndarray, h: float) -> np.ndarray:
    """Summation density (6) with the 1-D cubic spline (1), self-pair included."""
    n = x.size
    rho = np.empty(n)
    alpha_d = 1.0 / h
    for blk in _row_blocks(n):
        R = np.abs(x[blk, None] - x[None, :]) / h
        w = np.where(
            R < 1.0, 2.0 / 3.0 - R * R + 0.5 * R**3, np.where(R < 2.0, (2.0 - np.minimum(R, 2.0)) ** 3 / 6.0, 0.0)
        )
        rho[blk] = alpha_d * (w @ mj)
    return rho


def rhs_dense(x, v, e, m, h, gamma=GAMMA, alpha=1.0, beta=1.0, adiabatic_c=False):
    """Brute-force right-hand side over all pairs.

    Parameters: positions ``x``, velocities ``v``, specific internal energies ``e`` (1-D
    arrays of length N), particle mass ``m`` (scalar or length-N array), constant smoothing
    length ``h``; ``alpha``/``beta`` are the Monaghan viscosity coefficients.

    Returns ``(dv/dt, de/dt, rho, p)``.  Conventions: dx = x_i - x_j, grad_i W_ij,
    v_ij = v_i - v_j; Pi_ij only where v_ij x_ij < 0; phi = 0.1 h; sound speed
    c = sqrt((gamma - 1) e) (eq. 13 as the lab used it); the self-pair contributes to the
    density but not to the forces (its kernel gradient is zero).  ``adiabatic_c=True`` uses
    the adiabatic sound speed sqrt(gamma (gamma - 1) e) inside Pi instead (docs/physics.md, note on
    eq. 13); the default is the lab's form.
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    e = np.asarray(e, dtype=np.float64)
    n = x.size
    mj = np.broadcast_to(np.asarray(m, dtype=np.float64), (n,))
    h = float(h)

    rho = _density(x, mj, h)
    p = (gamma - 1.0) * rho * e
    c = np.sqrt((gamma * (gamma - 1.0) if adiabatic_c else (gamma - 1.0)) * np.maximum(e, 0.0))
    P = p / rho**2

    alpha_d = 1.0 / h
    eps2 = (0.1 * h) ** 2
    dvdt = np.empty(n)
    dedt = np.empty(n)
    for blk in _row_blocks(n):
        dx = x[blk, None] - x[None, :]  # x_ij
        r = np.abs(dx)
        R = r / h
        # grad_i W_ij, eq. (2); in 1-D dx / r = sign(dx), so the outer branch needs no 1/r.
        grad = alpha_d * np.where(
            R < 1.0,
            (-2.0 + 1.5 * R) * dx / h**2,
            np.where(R < 2.0, -0.5 * (2.0 - np.minimum(R, 2.0)) ** 2 * np.sign(dx) / h, 0.0),
        )
        dv = v[blk, None] - v[None, :]  # v_ij
        vx = dv * dx  # v_ij . x_ij
        phi = h * vx / (r * r + eps2)  # eq. (11)
        cbar = 0.5 * (c[blk, None] + c[None, :])  # eq. (12)
        rhobar = 0.5 * (rho[blk, None] + rho[None, :])
        visc = np.where(vx < 0.0, (-alpha * cbar * phi + beta * phi * phi) / rhobar, 0.0)  # (10)
        del phi, cbar, rhobar, r, R
        coef = (P[blk, None] + P[None, :] + visc) * grad  # (P_i + P_j + Pi_ij) grad_i W_ij
        del visc, grad
        dvdt[blk] = -(coef @ mj)  # eq. (9)
        dedt[blk] = 0.5 * ((coef * dv) @ mj)  # eq. (14)
    return dvdt, dedt, rho, p


def simulate(
    n: int = 400, h: float | None = None, t_end: float = 0.2, rtol=1e-3, atol=1e-6, adiabatic_c: bool = False
) -> dict:
    """Integrate the lab tube with solve_ivp(RK45) on y = [x, v, e].

    ``h=None`` means h = 0.01 * 400 / n (h = 0.01 at the lab's n = 400, fixed neighbour count).
    Returns the final ``x, v, e, rho, p``, ``wall_s`` (seconds inside solve_ivp), ``nfev`` and
    ``h``.  ``adiabatic_c`` is passed to :func:`rhs_dense` (default: the lab's c).
    """
    if h is None:
        h = 0.01 * 400.0 / n
    h = float(h)
    x0, v0, e0, m = lab_tube_initial(n)
    mj = np.full(n, m)

    def fun(_t, y):
        x, v, e = y[:n], y[n : 2 * n], y[2 * n :]
        dvdt, dedt, _, _ = rhs_dense(x, v, e, mj, h, adiabatic_c=adiabatic_c)
        return np.concatenate([v, dvdt, dedt])

    y0 = np.concatenate([x0, v0, e0])
    n_out = int(round(t_end / 0.005))
    t_eval = np.linspace(0.0, t_end, n_out + 1) if n_out >= 1 else None
    t0 = time.perf_counter()
    sol = solve_ivp(fun, (0.0, t_end), y0, method="RK45", t_eval=t_eval, rtol=rtol, atol=atol)
    wall = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    y = sol.y[:, -1]
    x, v, e = y[:n].copy(), y[n : 2 * n].copy(), y[2 * n :].copy()
    rho = _density(x, mj, h)
    p = (GAMMA - 1.0) * rho * e
    return {"x": x, "v": v, "e": e, "rho": rho, "p": p, "wall_s": wall, "nfev": int(sol.nfev), "h": h}


def time_rhs(n: int, h: float | None = None, calls: int = 3) -> float:
    """Mean seconds per RHS evaluation at the initial state (for estimating large-N runs)."""
    if h is None:
        h = 0.01 * 400.0 / n
    x, v, e, m = lab_tube_initial(n)
    rhs_dense(x, v, e, m, h)  # warm-up
    t0 = time.perf_counter()
    for _ in range(calls):
        rhs_dense(x, v, e, m, h)
    return (time.perf_counter() - t0) / calls


def _main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("n", type=int, nargs="?", default=400, help="particle count (default 400)")
    ap.add_argument("--h", type=float, default=None, help="smoothing length (default 0.01*400/N)")
    ap.add_argument("--t-end", type=float, default=0.2)
    ap.add_argument("--rhs-only", type=int, default=0, metavar="K", help="only time K RHS evaluations (no integration)")
    ap.add_argument(
        "--adiabatic-c", action="store_true", help="use c = sqrt(gamma (gamma-1) e) in the viscosity (default: lab's c)"
    )
    args = ap.parse_args(argv)

    if args.rhs_only:
        s = time_rhs(args.n, args.h, args.rhs_only)
        print(f"N={args.n}  {s:.4f} s per RHS evaluation ({args.rhs_only} calls)")
        return 0

    res = simulate(args.n, h=args.h, t_end=args.t_end, adiabatic_c=args.adiabatic_c)
    print(
        f"N={args.n}  h={res['h']:g}  t_end={args.t_end:g}  wall={res['wall_s']:.3f} s  "
        f"nfev={res['nfev']}  ({res['wall_s'] / res['nfev'] * 1e3:.3f} ms/RHS)"
    )
    try:
        from warpsph.verify.exact.riemann import GasState, RiemannSolution, l1_errors
    except ImportError as exc:  # the exact solver is optional for the benchmark itself
        print(f"(exact Riemann solver unavailable: {exc})")
        return 0
    left = GasState(LEFT_STATE[0], 0.0, LEFT_STATE[1])
    right = GasState(RIGHT_STATE[0], 0.0, RIGHT_STATE[1])
    sol = RiemannSolution(left, right, GAMMA, x0=0.0)
    errs = l1_errors(res["x"], res["rho"], res["v"], res["p"], res["e"], sol, args.t_end, window=(-0.4, 0.4))
    print(
        "L1 on |x|<0.4: "
        + "  ".join(f"{k}={float(val):.5f}" if np.isscalar(val) else f"{k}={val}" for k, val in errs.items())
    )
    return 0


if __name__ == "__main__":
    sys.exit(_main())
