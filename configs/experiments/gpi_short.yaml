# A short GPInfotaxis run for tests and docs: stable/corner, population 16,
# 3 generations, Infotaxis() with the thesis's best EI parameters.
name: gpi_short
description: "GPInfotaxis G1 on stable/corner, population 16, 3 generations"
method: gpi
environment: stable
start: corner
evaluations: 3
population: 16
generations: 3
seed: 1
validation_instances: 10
infotaxis:
  params_file: ei_stable_corner
