# Thesis 4.4 (GPInfotaxis): GSynGP G1 with Infotaxis() in the terminal set,
# its model fixed to the best EI parameters of the scenario (Table 4.15;
# replace params_file with your own EI run's --save file), map updated
# every 4 steps (0.5 Hz), stable environment, corner start.
name: gpi_stable_corner
description: "GPInfotaxis G1, stable/corner, F2 x 3 evaluations, population 500, 100 generations (thesis 4.4)"
method: gpi
algorithm: g1
environment: stable
start: corner
fitness: F2
evaluations: 3
population: 500
generations: 100
seed: 0
validation_instances: 30
infotaxis:
  params_file: ei_stable_corner
