# The shipped collision (scenes/collision.yaml: the same two lab planets, separation, impact
# parameter and speed) at 2 x 3000 particles instead of 2 x 300: h is 2.2x smaller, so the
# planets are round, layered bodies and the impact's tidal arms and the merged body's spiral show;
# the resolution that runs on a 2-core CPU in about 12 minutes (collision_hires.yaml,
# 2 x 50 000, needs a GPU or many hours here).
# The planet is relaxed once (global steps, at least 5 t_dyn and until settled: 11 t_dyn here;
# cached in ~/.cache/warpsph/relaxed, both bodies use it), then the collision runs with
# individual time steps and the direct gravity sum. Measured on 2 cores, one run after the
# other (docs/timesteps.md, "The medium-resolution scene"): stepping 617 s against 1726 s with
# global steps (2.8x), energy to 2.0e-4 of |E_grav| (global: 1.1e-5), the merged body's r50
# within 0.35 % of the global run's, momentum to 1.4e-7 M v_esc. Angular momentum drifts by
# 7e-5 M R v_esc (1e-4 of the collision's own); global steps keep it to round-off:
# --set integrator.timesteps=global (29 min of stepping).
# Run time measured on a 2-core CPU with nothing else running: 11 min in all with the kernels and
# the relaxed planet cached (10.3 min stepping; 0.6 min for the maps, the movie and the stills);
# with empty caches the start-up (kernel compilation and the relaxation) adds about 3 min once. It leaves about 0.75 GB in OUT (the maps 0.65 GB).

scene:
  name: collision_medium
  description: "the shipped collision at 2 x 3000 particles: individual time steps, direct gravity"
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
  timesteps: individual      # each particle on its own power-of-two time bin (2.8x faster here)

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
