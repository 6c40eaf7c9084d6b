# Speed against accuracy of the 3-D Sedov-Taylor blast (scenes/sedov.yaml, t = 0.05): particle
# count against the viscosity switch. Accuracy: |R_s / R_s,exact - 1| (the default metric for a
# sedov scene; L1 of rho, v_r, p are in points.csv); cost: total wall time. Global time steps.
#   python -m warpsph study scenes/studies/sedov.yaml        -> out/studies/sedov/
name: sedov
description: "sedov.yaml: 16^3, 22^3, 32^3 lattices x no switch / Morris & Monaghan / Cullen & Dehnen"
scene: ../sedov.yaml
sweep:
  initial.particles: [4096, 10648, 32768]
  hydro.viscosity.switch: [none, morris_monaghan, cullen_dehnen]
metric: shock_radius_error
cost: total
series: initial.particles
workers: 1
timeout_s: 3600
