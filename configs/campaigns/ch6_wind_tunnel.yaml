# Thesis chapter 6: controllers evolved in the stable simulated environment (GSynGP G1, F2 x
# 3 evaluations, one robot and cooperative teams of three, as 6.4-6.6) and deployed in the wind tunnel (6.1: the
# 4 x 3 m tunnel, 300 s) without evolving, in the three start regions, 30 trials each
# (180 runs). `world` compares each trial's best in simulation with the same controller in
# the tunnel; `approach` compares one robot with three in each world.
name: ch6_wind_tunnel
description: "Thesis chapter 6: stable-environment controllers (1 and 3 robots) in simulation and in the wind tunnel"
base: g1_stable_corner
factors:
  approach:
    G1: {robots: 1, primitives: osl}
    G3c: {robots: 3, primitives: osl_team}
  start: [corner, border, scattered]
  world:
    simulation: {}
transfers:
  world:
    wind_tunnel: {from: simulation, set: {environment: wind_tunnel}}
trials: 30
compare:
  - factor: world
    within: [approach, start]
    metrics: [success_rate, median_duration_s]
  - factor: approach
    within: [world, start]
    metrics: [success_rate, median_duration_s]
