# Thesis 4.3-4.4, Figures 4.10 and 4.13, Tables 4.16-4.27: tree controllers (G, GSynGP
# G1) against Evolutionary Infotaxis (EI), Infotaxis fitted to the detection map (IDB) and
# GPInfotaxis (GPI, with each scenario's EI parameters of Table 4.15), F2 x 3 evaluations,
# population 500, 100 generations, the 9 scenarios, 30 trials each (1,080 runs).
name: ch4_methods
description: "Thesis 4.3-4.4: G vs EI vs IDB vs GPI, 9 scenarios, 30 trials"
base: g1_stable_corner
factors:
  approach:
    G: {method: gp}
    EI: {method: ei}
    IDB: {method: idb}
    GPI: {method: gpi, infotaxis: {params_file: "ei_{environment}_{start}"}}
  environment: [stable, meandering, intermittent]
  start: [corner, border, scattered]
trials: 30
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
