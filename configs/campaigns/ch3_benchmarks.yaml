# Thesis chapter 3 (3.2, Table 3.1, Figures 3.x, Tables 3.2-3.10): standard GP against
# GSynGP with one iteration (G1), random iterations (GR) and half the distance (GH), on the
# two artificial-ant trails and the four symbolic-regression problems; population 500,
# 1000 generations, chapter-3 mutation, 30 trials (720 trials; each one process's work).
name: ch3_benchmarks
kind: gp_benchmark
description: "Thesis chapter 3: SGP vs G1/GR/GH on Santa Fe, Los Altos, K1, K3, P1, K12 (Table 3.1), 30 trials"
base: {generations: 1000, population: 500, mutation: chapter3}
factors:
  algorithm: [sgp, g1, gr, gh]
  problem: [santa_fe, los_altos, koza1, koza3, paige1, keijzer12]
trials: 30
compare:
  - factor: algorithm
    within: [problem]
