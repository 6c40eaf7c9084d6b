# Two gas planets of the SPH lab's kind colliding: the originating report's second scene, working.
# Units: SI. Each planet is scenes/planet.yaml's (gamma = 1.4, n = 2.5 polytrope, M = 1.7507e27 kg,
# R = 7e7 m, 300 particles), relaxed for 5 t_dyn first (t_dyn = 1714 s; cached, so both planets
# and later runs reuse one relaxation). Centre-of-mass frame: body 1 starts at
# (sqrt(d^2 - b^2), b, 0) from body 0 and approaches along -x.
#   separation d = 2e8 m: the planets' particles (out to 5.9e7 m) are 8e7 m apart at the start;
#   impact parameter b = 1.2e8 m: an oblique impact, about 45 degrees at contact;
#   relative speed: default sqrt(2 G M / d) = 4.8e4 m/s, the parabolic approach, which reaches
#   the mutual escape speed sqrt(2 G M / (2 R)) = 5.8e4 m/s at contact.
# First contact after about 3000 s: a graze; the planets separate to 3.9e8 m, fall back at about
# 42000 s and merge (cores inside each other, sloshing, by 70000 s).
# Change separation / impact_parameter / relative_speed / spin with --set, e.g.
#   python -m warpsph scenes/collision.yaml --set initial.impact_parameter=0
#   python -m warpsph scenes/collision.yaml --set initial.relative_speed=8.0e4

scene:
  name: collision
  description: "two lab gas planets (n = 2.5 polytropes), oblique impact at about the mutual escape speed"
  precision: float64

units:
  system: SI

gas:
  gamma: 1.4

initial:
  kind: planets
  bodies:
    - source: polytrope      # or lab_file / snapshot with file: PATH
      particles: 300
      mass: 1.7507e+27       # kg
      radius: 7.0e+7         # m
      spin: [0.0, 0.0, 0.0]  # rad/s, solid-body rotation added after relaxation
    - source: polytrope
      particles: 300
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
  vtk: true
  snapshots: true

render:                      # at the end of the run: OUT/movie.mp4 and OUT/stills/ (python -m render OUT)
  movie: true
  stills: true
  color_by: body             # surface-density maps, each planet in its own colour (log, one range)
  size: 1280x720
  fps: 24
