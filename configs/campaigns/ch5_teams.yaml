# Thesis 5.1-5.3, Figures 5.1-5.5: GSynGP (G1) controllers evolved for teams of 1, 3, 5 and
# 10 robots, individualistic (the OSL set) or cooperative (OSL with the team primitives),
# F2 x 3 evaluations, the 9 scenarios, 30 trials each (1,890 runs), and the thesis's G1toN
# (5.1): each trial's G1 controller deployed on N robots without evolving.
name: ch5_teams
description: "Thesis chapter 5: teams of 1/3/5/10 robots, with and without cooperation, G1toN, 9 scenarios, 30 trials"
base: g1_stable_corner
factors:
  approach:
    G1: {robots: 1, primitives: osl}
    G3: {robots: 3, primitives: osl}
    G5: {robots: 5, primitives: osl}
    G10: {robots: 10, primitives: osl}
    G3c: {robots: 3, primitives: osl_team}
    G5c: {robots: 5, primitives: osl_team}
    G10c: {robots: 10, primitives: osl_team}
  environment: [stable, meandering, intermittent]
  start: [corner, border, scattered]
transfers:
  approach:
    G1to3: {from: G1, set: {robots: 3}}
    G1to5: {from: G1, set: {robots: 5}}
    G1to10: {from: G1, set: {robots: 10}}
trials: 30
compare:
  # thesis 5.1 (Tables 5.1-5.6): one robot against its controller deployed on N
  - factor: approach
    levels: [G1, G1to3, G1to5, G1to10]
    within: [environment, start]
    metrics: [success_rate, median_duration_s]
  # thesis 5.2 (Tables 5.7-5.12): a team evolved with cooperation against N copies of G1
  # (the thesis's Wilcoxon tests these three pairs at 0.05 / 3)
  - factor: approach
    levels: [G3c, G1to3]
    within: [environment, start]
    metrics: [success_rate, median_duration_s]
  - factor: approach
    levels: [G5c, G1to5]
    within: [environment, start]
    metrics: [success_rate, median_duration_s]
  - factor: approach
    levels: [G10c, G1to10]
    within: [environment, start]
    metrics: [success_rate, median_duration_s]
  # beyond the thesis: teams evolved without the team primitives against those with
  - factor: approach
    levels: [G3, G3c, G5, G5c, G10, G10c]
    within: [environment, start]
    metrics: [success_rate, median_duration_s]
