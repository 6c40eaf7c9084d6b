# The shipped collision (scenes/collision.yaml: the same two lab planets, separation, impact
# parameter and speed) at 2 x 3000 particles instead of 2 x 300: h is 2.2x smaller, so the
# planets are round, layered bodies and the impact's tidal arms and the merged body's spiral show;
# the resolution that runs on a 2-core CPU in well under an hour (collision_hires.yaml, 2 x 50 000,
# needs a GPU or about 28 h here).
# The planet is relaxed once (global steps, at least 5 t_dyn and until settled: 11 t_dyn here;
# cached in ~/.cache/warpsph/relaxed, both bodies use it),
# then the collision runs with individual time steps: pairwise hydrodynamic kicks (momentum to
# round-off) and the block's gravity as two half kicks at the block's ends (the direct sum's
# torques cancel), docs/timesteps.md. Through the merger that keeps energy to 3.2e-4 of |E_grav|,
# momentum to 1e-15 M v_esc, angular momentum to 2.9e-6 M R v_esc and the merged body's r50
# within 1.1 % of a global-step run's, at 2/3 of the global run's force evaluations.
# Run time measured on a 2-core CPU with nothing else running, empty caches: 29 min in all
# (2.8 min start-up: kernel compilation and the relaxation; 25 min stepping; 1.5 min for the
# maps, the movie and the stills). It leaves about 0.8 GB in OUT (the maps 0.67 GB).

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
  timesteps: individual      # each particle on its own power-of-two time bin
  hydro_kicks: pairwise      # each pair's impulse shared between its members
  gravity_steps: split       # the block's gravity as half kicks at its ends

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
