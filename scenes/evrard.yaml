# Evrard's (1988) collapse (SWIFT's examples/EvrardCollapse_3D): a cold gas sphere,
# M = R = G = 1, rho = 1 / (2 pi r), at rest, e = 0.05 G M / R, gamma = 5/3, falling in under
# its own gravity; it bounces near t = 1 and settles into a hot core with an outgoing shock.
# Particles: a cubic lattice stretched radially (r -> r^(3/2)) so that M(<r) = r^2.
# Verification: kinetic, thermal, potential and total energy at every output against the 1-D
# spherically symmetric Lagrangian solution (warpsph/verify/exact/spherical_lagrangian.py,
# verification.shells shells), in summary.json under "spherical_collapse".
#   python -m warpsph scenes/evrard.yaml --set initial.particles=5000
# Global time steps; gravity by the Barnes-Hut tree (direct summation: gravity.method: direct).

scene:
  name: evrard
  description: "Evrard collapse, M = R = G = 1, u = 0.05 GM/R, gamma 5/3, stretched lattice"
  precision: float64

gas:
  gamma: 1.6666666666666667

initial:
  kind: evrard_sphere
  particles: 100000
  mass: 1.0
  radius: 1.0
  thermal_energy: 0.05

hydro:
  smoothing:
    mode: adaptive
    eta: 1.2
    fast: true
  viscosity:
    alpha: 1.0
    beta: 2.0
    switch: morris_monaghan
    alpha_min: 0.1
    balsara: true

gravity:
  G: 1.0
  method: tree
  opening_angle: 0.5

integrator:
  method: leapfrog
  courant: 0.3

time:
  t_end: 3.0
  output_interval: 0.1

output:
  vtk: false

verification:
  exact: spherical_collapse
  shells: 4000             # the 1-D reference is good to 0.4 % at t = 3 with 4000 (docs/verification-3d.md)
