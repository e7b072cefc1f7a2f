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
  - factor: approach
    within: [environment, start]
