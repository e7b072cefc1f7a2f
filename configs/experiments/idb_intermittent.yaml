# Thesis 4.3 (InfotaxisDB): the EI GA with fitness = RMSE between the model's
# expected detection map and the instance's time-averaged binary plume,
# intermittent environment (IDB has no start region; validation uses corner starts).
name: idb_intermittent
description: "IDB, intermittent, RMSE to the mean binary plume, population 500, 100 generations (thesis 4.3)"
method: idb
environment: intermittent
start: corner
population: 500
generations: 100
seed: 0
validation_instances: 30
