# Thesis 4.2.1.2, Figures 4.5-4.7 and Tables 4.6-4.14: reward shaping, F1/F2/F3 with one
# and three evaluations, GSynGP (G1), the 9 scenarios, 30 trials each (1,620 runs).
name: ch4_fitness
description: "Thesis 4.2.1.2: F1/F2/F3 x 1 or 3 evaluations, GSynGP G1, 9 scenarios, 30 trials"
base: g1_stable_corner
factors:
  approach:
    F1_1e: {fitness: F1, evaluations: 1}
    F2_1e: {fitness: F2, evaluations: 1}
    F3_1e: {fitness: F3, evaluations: 1}
    F1_3e: {fitness: F1, evaluations: 3}
    F2_3e: {fitness: F2, evaluations: 3}
    F3_3e: {fitness: F3, evaluations: 3}
  environment: [stable, meandering, intermittent]
  start: [corner, border, scattered]
trials: 30
compare:
  - factor: approach
    within: [environment, start]
