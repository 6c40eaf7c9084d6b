# The shipped collision (scenes/collision.yaml: the same two lab planets, separation, impact
# parameter and speed) at 2 x 3000 particles instead of 2 x 300: h is 2.2x smaller, so the
# planets are round, layered bodies and the impact's tidal arms and the merged body's spiral show;
# the resolution that runs on a 2-core CPU in about half an hour (collision_hires.yaml,
# 2 x 50 000, needs a GPU or about 28 h here).
# The planet is relaxed once (global steps, at least 5 t_dyn and until settled: 11 t_dyn here;
# cached in ~/.cache/warpsph/relaxed, both bodies use it), then the collision runs with global
# steps and the direct gravity sum: energy to 1e-5 of |E_grav|, momentum and angular momentum to
# round-off through the merger. Individual steps (--set integrator.timesteps=individual
# --set integrator.hydro_kicks=pairwise --set integrator.gravity_steps=split) evaluate 2/3 as
# often but save only 13 % of the stepping time on 2 cores here, for 30x the energy error and an
# angular momentum error of 3e-6 M R v_esc (docs/timesteps.md, "The medium-resolution scene").
# Run time measured on a 2-core CPU with nothing else running, empty caches: 34 min in all
# (3.2 min start-up: kernel compilation and the relaxation; 29 min stepping; 1 min for the
# maps, the movie and the stills). It leaves about 0.75 GB in OUT (the maps 0.65 GB).

scene:
  name: collision_medium
  description: "the shipped collision at 2 x 3000 particles: global steps, direct gravity"
  precision: float64

units:
  system: SI

gas:
  gamma: 1.4

initial:
  kind: planets
  bodies:
    - source: polytrope      # or lab_file / snapshot with file: PATH
      particles: 3000
      mass: 1.7507e+27       # kg
      radius: 7.0e+7         # m
      spin: [0.0, 0.0, 0.0]  # rad/s, solid-body rotation added after relaxation
    - source: polytrope
      particles: 3000
      mass: 1.7507e+27
      radius: 7.0e+7
      spin: [0.0, 0.0, 0.0]
  separation: 2.0e+8         # m, centre distance at the start
  impact_parameter: 1.2e+8   # m
  # relative_speed: 4.83e+4  # m/s; default sqrt(2 G (M0 + M1) / separation)
  relax:
    dynamical_times: 5.0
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

integrator:
  method: leapfrog
  courant: 0.3
  force_factor: 0.25

time:
  t_end: 80000.0             # s (47 t_dyn)
  output_interval: 500.0

output:
  vtk: false                 # the renderer reads the snapshots; ParaView frames: --set output.vtk=true
  snapshots: true

render:                      # at the end of the run: OUT/movie.mp4 and OUT/stills/ (python -m render OUT)
  movie: true
  stills: true
  color_by: body             # surface-density maps, each planet in its own colour (log, one range)
  size: 1280x720
  fps: 24
