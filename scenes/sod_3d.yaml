# Sod's (1978) shock tube in a periodic 3-D box (SWIFT's examples/HydroTests/SodShock_3D):
# rho 1 / 0.125, p 1 / 0.1, gamma 1.4, the tube x in [-0.5, 0.5] and its mirror image (box
# [-0.5, 1.5) along x, two interfaces, no ends), periodic in y and z over 0.1. Equal masses on
# two cubic lattices (spacings 1 : 2), each point jittered by up to 0.15 spacings (on the bare
# lattice the rarefaction stalls: p* 29 % high at any N). Scored at t = 0.2 by x alone against the exact Riemann
# solution: particle-mean L1 of rho, v_x, p, e over |x| < 0.4, in summary.json under
# "l1_errors" as for the 1-D tubes.
#   python -m warpsph scenes/sod_3d.yaml --set initial.particles=100000
# Global time steps.

scene:
  name: sod_3d
  description: "Sod (1978) in a periodic 3-D box, equal masses on two lattices"
  precision: float64

gas:
  gamma: 1.4

initial:
  kind: sod_box
  x_range: [-0.5, 0.5]
  interface: 0.0
  cross_section: 0.1
  particles: 20000
  jitter: 0.15
  seed: 0
  left:  {density: 1.0,   pressure: 1.0, velocity: 0.0}
  right: {density: 0.125, pressure: 0.1, velocity: 0.0}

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

integrator:
  method: leapfrog
  courant: 0.3

time:
  t_end: 0.2
  output_interval: 0.05

output:
  vtk: false

verification:
  exact: riemann
  window: [-0.4, 0.4]
