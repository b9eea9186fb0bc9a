# Every field a scenario file could hold when the schema was split by part, each set away from
# its default: it must keep loading with these values (tests/test_scenario_compat.py).
name: every field
description: "each field set, none to its default"
seed: 7
duration_s: 321.5
origin: {latitude_deg: 59.9, longitude_deg: 10.7, altitude_m: 3.0}
vessel:
  model: surge-yaw
  length_m: 4.0
  width_m: 2.0
  mass_kg: 180.0
  yaw_inertia_kgm2: 70.0
  surge_drag_nspm: 55.0
  sway_drag_nspm: 210.0
  yaw_drag_nmsprad: 85.0
  force_limit: 120.0
  start: {east_m: 5.0, north_m: -3.0, heading_deg: 45.0}
environment:
  current: {east_mps: 0.1, north_mps: -0.05}
  gusts: {std_n: 5.0, time_constant_s: 15.0}
sensors:
  gnss: {rate_hz: 4.0, noise_std_m: 0.7, bias_walk_m_per_sqrt_s: 0.02, heading_noise_std_deg: 2.0}
  velocity: {rate_hz: 8.0, noise_std_mps: 0.06, yaw_rate_noise_std_rps: 0.02}
  drop_probability: 0.01
  dropouts:
    - {topic: /nav/twist, start_s: 10.0, end_s: 12.0, frozen: true}
    - {topic: /optical/Front/image_raw, start_s: 20.0, end_s: 21.0}
  faults:
    - {topic: /nav/twist, start_s: 30.0, end_s: 31.0, kind: bias, size: 0.5}
    - {topic: /nav/pose, start_s: 40.0, end_s: 45.0, kind: spike, size: 20.0}
mission:
  waypoints:
    - {east_m: 100.0, north_m: 20.0}
    - {east_m: 200.0, north_m: 0.0}
  cruise_speed_mps: 1.2
  goal_radius_m: 4.0
  berth: {east_m: 250.0, north_m: 10.0, heading_deg: 30.0, approach_m: 20.0, speed_mps: 0.25,
          goal_radius_m: 0.8}
obstacles:
  - {east_m: 50.0, north_m: 5.0, heading_deg: 10.0, length_m: 8.0, width_m: 3.0,
     velocity: {east_mps: -0.5, north_mps: 0.2}}
perception:
  kind: oracle
  range_m: 120.0
  fov_deg: 90.0
  rate_hz: 2.0
  noise_std_m: 0.3
  detector: oracle-boxes
  search_every: 3
  camera: {width_px: 800, height_px: 450, hfov_deg: 90.0, rate_hz: 2.0, mount_m: [0.8, 0.1, 1.6],
           pitch_deg: 2.0}
control:
  planner: {kind: waypoints, degree: 4, intervals: 12, horizon_m: 100.0, safety_distance_m: 2.5,
            max_speed_mps: 1.4, max_accel_mps2: 0.2, max_obstacles: 4, max_solve_s: 3.0}
  path_following: {eps_m: [1.2, 0.1], kp: 0.4, k_e: 0.6, rate_hz: 12.0}
  safety:
    axis_ratio: 0.7
    alpha_per_s: 0.4
    margin_m: 1.5
    disturbance_bound_mps: 0.1
    surge_min_mps: -0.2
    surge_max_mps: 1.8
    yaw_rate_max_rps: 0.5
    safe_speed: {blind_after_s: 3.0, sight_m: 90.0, unseen_speed_mps: 1.2, decel_mps2: 0.25,
                 blind_alteration_deg: 25.0, blind_heading_gain_per_s: 0.4}
  inner_loop: {kind: pi, rate_hz: 25.0, nominal_mass_kg: 160.0, nominal_surge_drag_nspm: 52.0,
               nominal_yaw_inertia_kgm2: 65.0, nominal_yaw_drag_nmsprad: 82.0}
interface: {force_y: port, force_n: port, twist_y: port, twist_yaw_rate: port}
