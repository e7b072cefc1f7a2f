# Wind-tunnel arena of thesis chapter 6.1: 4 m x 3 m, laminar 0.3 m/s, ethanol
# atomiser at (0.85, 1.5) m releasing ~153.51 ug/s, 300 s, success within 0.3 m.
# The thesis gives no filament parameters for it: those of the stable
# environment are used, with no turbulence (laminar) and a 0.5 m wind grid.
name: wind_tunnel
description: "Wind tunnel (thesis 6.1): 4 x 3 m, laminar 0.3 m/s, source at (0.85, 1.5) m, 300 s"
arena: {width_m: 4.0, height_m: 3.0}
wind: {speed_mps: 0.3, turbulence_std_mps: 0.0, grid_spacing_m: 0.5, diffusivity_m2ps: 8.0}
filaments: {initial_radius_m: 0.0316, growth_rate_m2ps: 0.02, random_motion_frac: 0.05}
sources:
  - region: {x_min: 0.85, x_max: 0.85, y_min: 1.5, y_max: 1.5}
    emission_mgps: 0.15351
    filament_rate_hz: 1.0
# The thesis's world as read in docs/fidelity.md: concentrations x 1.4e-5 (the scale at which
# the stable plume reaches the downwind wall in a minority of instances), no sensor filter.
sensor: {concentration_scale: 1.4e-5, filter_alpha: 1.0, detection_threshold_ngm3: 10.0,
         saturation_threshold_ngm3: 500.0}
robot: {radius_m: 0.08, max_speed_mps: 0.5}
dt_s: 0.5
time_limit_s: 300.0
success_radius_m: 0.3
# Thesis 6.1.1. Its border and scattered rectangles are printed with swapped
# corners; read as the downwind strip and the whole usable floor.
start_regions:
  corner:
    - {x_min: 3.1, x_max: 3.6, y_min: 1.9, y_max: 2.7}
    - {x_min: 3.1, x_max: 3.6, y_min: 0.3, y_max: 1.1}
  border:
    - {x_min: 3.1, x_max: 3.6, y_min: 0.3, y_max: 2.7}
  scattered:
    - {x_min: 0.4, x_max: 3.6, y_min: 0.3, y_max: 2.7}
