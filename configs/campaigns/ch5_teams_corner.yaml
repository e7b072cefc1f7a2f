# ch5_teams cut to fit one session on this 2-core machine (docs/reproduction.md): the
# three environments at the corner start, 30 trials each, but population 50 and 20
# generations instead of the thesis's 500 and 100. The thesis's own comparison (5.1-5.2):
# G1, G1toN (each trial's G1 controller deployed on N robots without evolving: the
# thesis's "acting individually") and G3c/G5c/G10c (evolved on N robots with the team
# primitives: the thesis's cooperative G_3/G_5/G_10). ch5_teams also evolves teams without
# the team primitives (G3/G5/G10), which the thesis does not; they are left out here.
name: ch5_teams_corner
description: "Thesis chapter 5 at reduced budget: G1, G1to3/5/10, G3c/5c/10c, 3 environments x corner, 30 trials, population 50, 20 generations"
base: g1_stable_corner
set: {population: 50, generations: 20}
factors:
  approach:
    G1: {robots: 1, primitives: osl}
    G3c: {robots: 3, primitives: osl_team}
    G5c: {robots: 5, primitives: osl_team}
    G10c: {robots: 10, primitives: osl_team}
  environment: [stable, meandering, intermittent]
  start: [corner]
transfers:
  approach:
    G1to3: {from: G1, set: {robots: 3}}
    G1to5: {from: G1, set: {robots: 5}}
    G1to10: {from: G1, set: {robots: 10}}
trials: 30
# the thesis always went on with Friedman and Wilcoxon: its KS rejected every sample,
# which a KS of the raw values against N(0, 1) does (docs/reproduction.md)
normality: ks_raw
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
