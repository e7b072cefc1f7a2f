# Intermittent-meandering environment (thesis Table 4.1, "I. M. Env."): sparse, fast-dissipating filaments.
name: intermittent
description: "Intermittent-meandering plume: Ws 1.0 m/s, Wv 0.1, wind grid 10 m, Fr 0.05 Hz, gamma 0.05 (thesis Table 4.1)"
arena: {width_m: 40.0, height_m: 40.0}
wind: {speed_mps: 1.0, turbulence_std_mps: 0.1, grid_spacing_m: 10.0, diffusivity_m2ps: 8.0, boundary: outflow}
filaments: {initial_radius_m: 0.0316, growth_rate_m2ps: 0.05, random_motion_frac: 0.05}
sources:
  - region: {x_min: 8.0, x_max: 14.0, y_min: 19.2, y_max: 21.2}
    emission_mgps: 1.23
    filament_rate_hz: 0.05
# The thesis's world as read in docs/fidelity.md: concentrations x 1.4e-5 (the scale at which
# the stable plume reaches the downwind wall in a minority of instances), no sensor filter.
sensor: {concentration_scale: 1.4e-5, filter_alpha: 1.0, detection_threshold_ngm3: 10.0,
         saturation_threshold_ngm3: 500.0}
robot: {radius_m: 0.08, max_speed_mps: 0.5}
dt_s: 0.5
time_limit_s: 600.0
success_radius_m: 0.5
# Start regions (thesis 4.1.1.4). A list alternates by evaluation number:
# the first rectangle on odd evaluations (1, 3, ...), the second on even ones.
start_regions:
  corner:
    - {x_min: 38.0, x_max: 40.0, y_min: 0.0, y_max: 10.0}
    - {x_min: 38.0, x_max: 40.0, y_min: 30.0, y_max: 40.0}
  border:
    - {x_min: 38.0, x_max: 40.0, y_min: 1.0, y_max: 39.0}
  scattered:
    - {x_min: 1.0, x_max: 39.0, y_min: 1.0, y_max: 39.0}
