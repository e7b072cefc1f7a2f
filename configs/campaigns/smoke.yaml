# The smallest campaign worth its statistics: GSynGP (G1) against standard GP on the
# stable environment's corner scenario, 5 paired trials at a small population.
# `plumeforge campaign run smoke --local` finishes it in a few minutes; the tests use it.
name: smoke
description: "G1 vs SGP on stable/corner: 5 trials, population 40, 6 generations, validation on 10 instances"
base: quick
set: {population: 40, generations: 6, validation_instances: 10}
factors:
  algorithm: [g1, sgp]
  environment: [stable]
  start: [corner]
trials: 5
compare:
  - factor: algorithm
    within: [environment, start]
