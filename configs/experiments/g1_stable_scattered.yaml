# Thesis chapter 4.2 (Table 4.2): GSynGP G1 evolving a single-robot search
# strategy for the stable environment, scattered start region.
name: g1_stable_scattered
description: "GSynGP G1, stable/scattered, F2 x 3 evaluations, population 500, 100 generations (thesis 4.2)"
algorithm: g1
environment: stable
start: scattered
robots: 1
fitness: F2
evaluations: 3
population: 500
generations: 100
seed: 0
validation_instances: 30
