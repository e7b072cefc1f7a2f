# Thesis 4.2.1.1, Figure 4.4 and Tables 4.3-4.5: GSynGP (G1) with F1 and 1, 3, 5 or 10
# evaluations per individual, in the 9 scenarios, 30 trials each (1,080 runs).
name: ch4_evaluations
description: "Thesis 4.2.1.1: F1 with 1/3/5/10 evaluations, GSynGP G1, 9 scenarios, 30 trials"
base: g1_stable_corner
set: {fitness: F1}
factors:
  evaluations: [1, 3, 5, 10]
  environment: [stable, meandering, intermittent]
  start: [corner, border, scattered]
trials: 30
compare:
  - factor: evaluations
    within: [environment, start]
