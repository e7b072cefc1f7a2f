# Thesis chapter 3 on the Santa Fe trail alone, at the full protocol (Table 3.1: population
# 500, 1000 generations, 30 trials): SGP vs G1/GR/GH (120 trials, about half an hour on
# this 2-core machine). A part of ch3_benchmarks that fits a session.
name: ch3_santa_fe
kind: gp_benchmark
description: "Thesis chapter 3, Santa Fe trail: SGP vs G1/GR/GH, population 500, 1000 generations, 30 trials"
base: {problem: santa_fe, generations: 1000, population: 500, mutation: chapter3}
factors:
  algorithm: [sgp, g1, gr, gh]
trials: 30
# the thesis always went on with Friedman and Wilcoxon: its KS rejected every sample,
# which a KS of the raw values against N(0, 1) does (docs/reproduction.md)
normality: ks_raw
compare:
  - factor: algorithm
    metrics: [best_train, mean_final_size, best_size]  # an ant trail has no test set
