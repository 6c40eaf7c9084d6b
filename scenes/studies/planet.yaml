# Speed against accuracy for the single gas planet (scenes/planet.yaml: relaxed, then 20 000 s
# = 11.7 t_dyn undamped). Accuracy: the conservation of energy (|E(t) - E(0)| / |E_grav(0)|, the
# default metric), of angular momentum and the drift of r90 (see warpsph/studies/report.py).
# Cost: stepping wall time; start-up holds the relaxation, which runs once per planet and is
# cached (~/.cache/warpsph/relaxed), so it is not part of a run's cost.
#   python -m warpsph study scenes/studies/planet.yaml              -> out/studies/planet/
# 300 and 1000 particles; leapfrog at Courant 0.15 / 0.3 / 0.6, RK4, RK45 at two tolerances,
# float32; at 300 particles also eta (neighbour number) and the viscosity constants (each of
# these relaxes its own planet first).
name: planet
description: "single relaxed planet (planet.yaml), 300 and 1000 particles; integrator, Courant, rtol, precision, eta and viscosity knobs"
scene: ../planet.yaml
sweep:
  - initial.bodies[0].particles: [300, 1000]
    integrator.method: [leapfrog]
    integrator.courant: [0.15, 0.3, 0.6]
  - initial.bodies[0].particles: [300, 1000]
    integrator.method: [rk4]
    integrator.courant: [0.6]
  - initial.bodies[0].particles: [300, 1000]
    integrator.method: [rk45]
    integrator.rtol: [1.0e-3, 1.0e-5]
  - initial.bodies[0].particles: [300, 1000]
    integrator.method: [leapfrog]
    integrator.courant: [0.3]
    scene.precision: [float32]
  - initial.bodies[0].particles: [300]
    integrator.method: [leapfrog]
    integrator.courant: [0.3]
    hydro.smoothing.eta: [1.0, 1.5]
  - initial.bodies[0].particles: [300]
    integrator.method: [leapfrog]
    integrator.courant: [0.3]
    hydro.viscosity.alpha: [0.5]
    hydro.viscosity.beta: [1.0]
metric: energy_error
cost: stepping
series: initial.bodies[0].particles
timeout_s: 3600
