# ch4_methods cut to fit one session on this 2-core machine (docs/reproduction.md): the
# three environments at the corner start, 30 trials each, but population 50 and 20
# generations instead of the thesis's 500 and 100 (1/50 of its evaluations: the full
# 360 runs would take about 40 hours here). G vs EI vs IDB vs GPI, F2 x 3 evaluations,
# each trial's best validated on 30 instances.
name: ch4_methods_corner
description: "Thesis 4.3-4.4 at reduced budget: G vs EI vs IDB vs GPI, 3 environments x corner, 30 trials, population 50, 20 generations"
base: g1_stable_corner
set: {population: 50, generations: 20}
factors:
  approach:
    G: {method: gp}
    EI: {method: ei}
    IDB: {method: idb}
    GPI: {method: gpi, infotaxis: {params_file: "ei_{environment}_{start}"}}
  environment: [stable, meandering, intermittent]
  start: [corner]
trials: 30
# the thesis always went on with Friedman and Wilcoxon: its KS rejected every sample,
# which a KS of the raw values against N(0, 1) does (docs/reproduction.md)
normality: ks_raw
compare:
  # thesis 4.3 (Tables 4.16-4.21): the Infotaxis variants against the tree controllers
  - factor: approach
    levels: [IDB, EI, G]
    within: [environment, start]
    metrics: [success_rate, median_duration_s]
  # thesis 4.4 (Tables 4.22-4.27): GPInfotaxis against both
  - factor: approach
    levels: [G, EI, GPI]
    within: [environment, start]
    metrics: [success_rate, median_duration_s]
