# Speed against accuracy of Evrard's collapse (scenes/evrard.yaml, to t = 3): particle count
# (2000 and 5000 asked, 2176 and 5616 on the stretched lattice) against the viscosity switch
# (none, Morris & Monaghan, Cullen & Dehnen): 6 points, all with individual time steps (base:
# integrator.timesteps: individual; global steps cost about 10x more here, ~1 h at 9328).
# Accuracy: the largest deviation of E_kin, E_th, E_pot from the 1-D Lagrangian reference over
# the outputs, in |E_pot(0)| (collapse_energy_error, the default for this scene; energy_error,
# the total's drift, is in points.csv); cost: total wall time. One point at a time, one thread
# each: 44 min on this 2-core machine at load 3-6 (the 5616-particle points 8-11 min each; about
# 5 min each when the machine was quieter); docs/verification-3d.md, "Studies".
#   WARPSPH_THREADS=1 python -m warpsph study scenes/studies/evrard.yaml   -> out/studies/evrard/
name: evrard
description: "evrard.yaml, individual time steps: 2176, 5616 particles x no switch / Morris & Monaghan / Cullen & Dehnen"
scene: ../evrard.yaml
base:
  integrator.timesteps: individual
sweep:
  initial.particles: [2000, 5000]
  hydro.viscosity.switch: [none, morris_monaghan, cullen_dehnen]
metric: collapse_energy_error
cost: total
series: initial.particles
workers: 1
timeout_s: 1500
