# Speed against accuracy of Sod's tube in the periodic 3-D box (scenes/sod_3d.yaml, t = 0.2):
# particle count against the viscosity switch. Accuracy: L1(rho) over |x| < 0.4 against the
# exact Riemann solution; cost: total wall time.
#   python -m warpsph study scenes/studies/sod_3d.yaml        -> out/studies/sod_3d/
name: sod_3d
description: "sod_3d.yaml: 20 000 and 50 000 particles x no switch / Morris & Monaghan / Cullen & Dehnen"
scene: ../sod_3d.yaml
sweep:
  initial.particles: [20000, 50000]
  hydro.viscosity.switch: [none, morris_monaghan, cullen_dehnen]
metric: l1_density
cost: total
series: initial.particles
workers: 1
timeout_s: 7200
