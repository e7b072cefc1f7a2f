# Thesis chapter 3 on the Koza-1 problem alone, at the full protocol (Table 3.1: population
# 500, 1000 generations, 30 trials): SGP vs G1/GR/GH, 120 trials. A part of ch3_benchmarks
# that fits a session on this 2-core machine.
name: ch3_koza1
kind: gp_benchmark
description: "Thesis chapter 3, Koza-1 (x^4+x^3+x^2+x): SGP vs G1/GR/GH, population 500, 1000 generations, 30 trials"
base: {problem: koza1, generations: 1000, population: 500, mutation: chapter3}
factors:
  algorithm: [sgp, g1, gr, gh]
trials: 30
# the thesis always went on with Friedman and Wilcoxon: its KS rejected every sample,
# which a KS of the raw values against N(0, 1) does (docs/reproduction.md)
normality: ks_raw
compare:
  - factor: algorithm
    metrics: [best_train, best_test, mean_final_size, best_size]
