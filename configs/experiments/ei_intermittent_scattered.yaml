# Thesis 4.3 (Evolutionary Infotaxis): a GA over Infotaxis's Df, R, tau
# (LHS init, arithmetic crossover 0.5, 1 % Gaussian mutation, Table 4.2
# otherwise), fitness F2 x 3 Infotaxis searches, intermittent environment, scattered start.
name: ei_intermittent_scattered
description: "EI, intermittent/scattered, F2 x 3 evaluations, population 500, 100 generations (thesis 4.3)"
method: ei
environment: intermittent
start: scattered
fitness: F2
evaluations: 3
population: 500
generations: 100
seed: 0
validation_instances: 30
