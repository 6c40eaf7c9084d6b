# Speed against accuracy of the 3-D Sedov-Taylor blast (scenes/sedov.yaml, t = 0.05): particle
# count (16^3, 22^3, 32^3, 40^3 lattices) against the viscosity switch (none, Morris & Monaghan,
# Cullen & Dehnen): 12 points. Accuracy: |R_s / R_s,exact - 1| (the default metric for a sedov
# scene; L1 of rho, v_r, p are in points.csv); from 32^3 on it is below 1 % and changes sign
# from count to count, so there it does not rank the switches. Cost: total wall time. Global
# time steps. One point at a time, one thread each: 14 min 20 s on this 2-core machine with the
# other core busy (docs/verification-3d.md, "Studies").
#   WARPSPH_THREADS=1 python -m warpsph study scenes/studies/sedov.yaml   -> out/studies/sedov/
name: sedov
description: "sedov.yaml: 16^3, 22^3, 32^3, 40^3 lattices x no switch / Morris & Monaghan / Cullen & Dehnen"
scene: ../sedov.yaml
sweep:
  initial.particles: [4096, 10648, 32768, 64000]
  hydro.viscosity.switch: [none, morris_monaghan, cullen_dehnen]
metric: shock_radius_error
cost: total
series: initial.particles
workers: 1
timeout_s: 900
