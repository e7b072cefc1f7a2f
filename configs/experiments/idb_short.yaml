# A short IDB run for tests and docs (seconds): stable, population 20, 8 generations.
name: idb_short
description: "IDB on stable, RMSE to the mean binary plume, population 20, 8 generations"
method: idb
environment: stable
start: corner
population: 20
generations: 8
seed: 1
validation_instances: 10
