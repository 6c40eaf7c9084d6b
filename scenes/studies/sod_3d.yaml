# Speed against accuracy of Sod's tube in the periodic 3-D box (scenes/sod_3d.yaml, t = 0.2):
# particle count (5625, 11 250, 19 440) against the viscosity switch (none, Morris & Monaghan,
# Cullen & Dehnen): 9 points. The cross section follows the count (derived): 0.2 at 5625, where
# the kernel support would not fit the scene's 0.1, and 0.1 from 11 250 on; spacings d_L / d_R
# 1/50 / 1/25, 1/100 / 1/50, 1/120 / 1/60 (the first two boxes are both 5 right-state spacings
# across). Accuracy: L1(rho) over |x| < 0.4 against the exact Riemann solution; cost: total wall
# time. Global time steps. One point at a time, one thread each: 8 min 20 s on this 2-core
# machine with the other core busy (docs/verification-3d.md, "Studies").
#   WARPSPH_THREADS=1 python -m warpsph study scenes/studies/sod_3d.yaml   -> out/studies/sod_3d/
name: sod_3d
description: "sod_3d.yaml: 5625 (cross section 0.2), 11 250 and 19 440 (0.1) particles x no switch / Morris & Monaghan / Cullen & Dehnen"
scene: ../sod_3d.yaml
sweep:
  initial.particles: [5625, 11250, 19440]
  hydro.viscosity.switch: [none, morris_monaghan, cullen_dehnen]
derived:
  # 0.2 at 5625 particles (1125 / 5625), 0.1 from 11 250 on (the counts swept)
  initial.cross_section: "max(0.1, min(0.2, 1125 / initial.particles))"
metric: l1_density
cost: total
series: initial.particles
workers: 1
timeout_s: 900
