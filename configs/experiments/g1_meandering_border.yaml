# Thesis chapter 4.2 (Table 4.2): GSynGP G1 evolving a single-robot search
# strategy for the meandering environment, border start region.
name: g1_meandering_border
description: "GSynGP G1, meandering/border, F2 x 3 evaluations, population 500, 100 generations (thesis 4.2)"
algorithm: g1
environment: meandering
start: border
robots: 1
fitness: F2
evaluations: 3
population: 500
generations: 100
seed: 0
validation_instances: 30
