# Sedov-Taylor point explosion (Sedov 1959; SWIFT's examples/HydroTests/SedovBlast_3D):
# E = 1 deposited kernel-weighted around the centre of a uniform cube (rho = 1, side 1,
# p = 1e-6), gamma = 5/3, on a cubic lattice. At t = 0.05 the exact shock radius is
# R_s = 1.15167 (E t^2 / rho)^(1/5) = 0.3475, a third of the box; its edges (free, cold) stay
# far outside. Verification: shock radius (the kinetic-energy-weighted mean radius divided by
# the exact solution's <r>_K / R_s, warpsph/verify/spherical_errors.py), peak compression
# (exact 4) and particle-mean L1 of rho, v_r, p over r < 1.2 R_s against the exact solution
# (warpsph/verify/exact/sedov.py), in summary.json under "sedov".
#   python -m warpsph scenes/sedov.yaml --set initial.particles=10000
# Global time steps: the hot centre sets everyone's dt.

scene:
  name: sedov
  description: "3-D Sedov-Taylor blast, E = 1, rho = 1, gamma 5/3, cubic lattice"
  precision: float64

gas:
  gamma: 1.6666666666666667

initial:
  kind: sedov_blast
  particles: 97336         # 46^3
  box_size: 1.0
  density: 1.0
  energy: 1.0
  ambient_pressure: 1.0e-6

hydro:
  smoothing:
    mode: adaptive
    eta: 1.2               # ~58 neighbours with the cubic spline
    fast: true
  viscosity:
    alpha: 1.0
    beta: 2.0
    switch: morris_monaghan
    alpha_min: 0.1
    balsara: true

integrator:
  method: leapfrog
  courant: 0.3

time:
  t_end: 0.05
  output_interval: 0.01

output:
  vtk: false

verification:
  exact: sedov
  window: [0.0, 1.2]       # radii, in exact shock radii
