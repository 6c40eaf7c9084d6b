# Speed against accuracy of Evrard's collapse (scenes/evrard.yaml, to t = 3): particle count
# against the viscosity switch. Accuracy: the largest deviation of E_kin, E_th, E_pot from the
# 1-D Lagrangian reference over the outputs, in |E_pot(0)| (collapse_energy_error, the default
# for this scene; energy_error, the total's drift, is in points.csv); cost: total wall time.
#   python -m warpsph study scenes/studies/evrard.yaml        -> out/studies/evrard/
name: evrard
description: "evrard.yaml: ~2000, 5000, 10 000 particles x no switch / Morris & Monaghan / Cullen & Dehnen"
scene: ../evrard.yaml
sweep:
  initial.particles: [2000, 5000, 10000]
  hydro.viscosity.switch: [none, morris_monaghan, cullen_dehnen]
metric: collapse_energy_error
cost: total
series: initial.particles
workers: 1
timeout_s: 7200
