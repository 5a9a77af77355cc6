scenario: firefighting
drones: 100
speed: 10.0
freq: 30.0
max_sim_time: 1500.0
seed: 0
domain_size: 100.0
dimensions: 2
swarm:
  inertia: 0.7
  u: 0.5
  stochastic: true
  k_ca: 0.7
  k_sigma: 1000.0
  r_ref: 0.1
  stencil_dx: 0.1
  collision_distance: 0.6
  collision_count: pair_ticks
  altitude: 10.0
  altitude_band_m: 10.0
  avoidance: stigmergy
signal:
  hears_itself: true
  path_loss_exponent: 2.0
  shadowing_db: 0.0
  quantisation_db: 0.0
  sensitivity_db: -200.0
  delay_ticks: 0
dynamics:
  model: kinematic
  time_constant_s: 0.1
  max_acceleration_m_s2: 20.0
avoidance_settings:
  orca:
    sensing_radius_m: 10.0
    time_horizon_s: 0.25
    max_neighbours: 10
    radius_m: 0.35
  potential_field:
    sensing_radius_m: 3.0
    gain: 13.3
  separation:
    sensing_radius_m: 3.0
    gain: 13.3
crossing:
  radius: 45.0
  spacing: 2.5
  disc_drones: 0
  jitter: 0.2
  arrival_tolerance: 1.0
mission:
  initialisation_s: 3.0
  water_capacity_kg: 10.0
  attractor: pso
  pour_rate_kg_s: 20.0
  drop_radius_m: 0.5
  water_temperature_k: 293.15
  pour_radius_m: 2.0
  refill_below: 0.3
  fire_k: 500.0
  forget_drop_k: 100.0
  memory_s: 20.0
  reading_radius_m: 0.5
  battery_range_m: 800.0
  recharge_below: 0.3
  recharge_s: 10.0
  slot_spacing_m: 2.0
  slot_tolerance_m: 1.5
  dock_origin_m:
  - 2.0
  - 2.0
  reservoir_origin_m:
  - 2.0
  - 80.0
  waiting_origin_m:
  - 25.0
  - 30.0
  waiting_spacing_m: 3.0
  exploration_margin_m: 5.0
  recruit_spread_m: 20.0
  quiet_distance_m: 100.0
  check_distance_m: 550.0
  landed_s: 60.0
  landing_priority: 6
fire:
  cell_size_m: 0.5
  ambient_temperature_k: 300.0
  diffusivity_m2_s: 0.01
  heat_release_k_s: 187.93
  activation_temperature_k: 558.49
  cooling_rate_per_s: 0.0090906
  fuel_burn_rate_per_s: 0.1625
  ignition_temperature_k: 500.0
  burnout_fuel_fraction: 0.01
  wind_m_s:
  - 0.0
  - 0.0
  ignition_points_m:
  - - 70.0
    - 70.0
  - - 60.0
    - 30.0
  - - 30.0
    - 75.0
  ignition_radius_m: 5.0
  ignition_spot_temperature_k: 1000.0
  water_model: mass_average
  surface_areal_mass_kg_m2: 2.0
  surface_specific_heat_j_kg_k: 1500.0
lockstep:
  resend_after_s: 0.25
  resend_after_ticks: 4.0
  drone_timeout_s: 5.0
  hold_up_s: 2.5
  startup_timeout_s: 300.0
