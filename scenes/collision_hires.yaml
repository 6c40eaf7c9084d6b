# The shipped collision (scenes/collision.yaml: the same two lab planets, separation, impact
# parameter and speed) at 2 x 50 000 particles instead of 2 x 300: h is 5.5x smaller, so the
# impact's shocks, the tidal arms and the merged body's layers are resolved.
# Each planet is relaxed once for 5-6 t_dyn (global steps) and cached in ~/.cache/warpsph/relaxed,
# then the collision runs with individual time steps and tree gravity.
# Run time measured on a 2-core CPU with nothing else running (python benchmarks/bench_hires.py
# --blocks 8, from the relaxed planets' first blocks): about 42 min of relaxation (once, cached;
# 2364 global steps), then 0.25 wall s per simulated s, about 5.5 h to t_end (global steps, on a
# slower day: 14.1 h); a real run stepped at 0.33 wall s per simulated s to first contact (4500 s)
# and at 0.24 on through the impact and the graze to 16 870 s (docs/timesteps.md, "The
# high-resolution collision").
# Checkpoints every 10 min of wall time: python -m warpsph --resume OUT continues.

scene:
  name: collision_hires
  description: "the shipped collision at 2 x 50 000 particles: individual time steps, tree gravity"
  precision: float64

units:
  system: SI

gas:
  gamma: 1.4

initial:
  kind: planets
  bodies:
    - source: polytrope      # or lab_file / snapshot with file: PATH
      particles: 50000
      mass: 1.7507e+27       # kg
      radius: 7.0e+7         # m
      spin: [0.0, 0.0, 0.0]  # rad/s, solid-body rotation added after relaxation
    - source: polytrope
      particles: 50000
      mass: 1.7507e+27
      radius: 7.0e+7
      spin: [0.0, 0.0, 0.0]
  separation: 2.0e+8         # m, centre distance at the start
  impact_parameter: 1.2e+8   # m
  # relative_speed: 4.83e+4  # m/s; default sqrt(2 G (M0 + M1) / separation)
  relax:
    dynamical_times: 5.0
    max_dynamical_times: 6.0   # a fixed budget: 5 t_dyn, one more if not settled
    damping_time: 0.5        # in t_dyn
    cache: true

hydro:
  smoothing:
    mode: adaptive           # h = eta (m/rho)^(1/3) with grad-h terms (constant: length 1.0e+7)
    eta: 1.2
    tolerance: 1.0e-6
  viscosity:
    alpha: 1.0
    beta: 2.0

gravity:
  G: 6.674e-11
  method: tree               # Barnes-Hut, opening angle 0.5 (median force error 5e-4)

integrator:
  method: leapfrog
  courant: 0.3
  force_factor: 0.25
  timesteps: individual      # each particle on its own power-of-two time bin

time:
  t_end: 80000.0             # s (47 t_dyn)
  output_interval: 500.0

output:
  vtk: false                 # the renderer reads the snapshots (161 x 10 MB); VTK frames would add 0.8 GB
  snapshots: true

render:                      # at the end of the run: OUT/movie.mp4 and OUT/stills/ (python -m render OUT)
  movie: true
  stills: true
  color_by: body             # surface-density maps, each planet in its own colour (log, one range)
  size: 1280x720
  fps: 24
