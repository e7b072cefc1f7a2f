# A short EI run for tests and docs (seconds): stable/corner, population 16, 6 generations.
name: ei_short
description: "EI on stable/corner, F2 x 3 evaluations, population 16, 6 generations"
method: ei
environment: stable
start: corner
evaluations: 3
population: 16
generations: 6
seed: 1
validation_instances: 10
