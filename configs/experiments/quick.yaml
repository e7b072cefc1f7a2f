# A quick GSynGP run (minutes on a laptop): the thesis's chapter-4 setup at a
# smaller population and fewer generations.
name: quick
description: "GSynGP G1 on stable/corner, F2 x 3 evaluations, population 200, 30 generations"
algorithm: g1
environment: stable
start: corner
robots: 1
fitness: F2
evaluations: 3
population: 200
generations: 30
seed: 1
validation_instances: 30
