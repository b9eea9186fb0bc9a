# Several waypoints and no obstacles: the path follower and the inner loop alone.
name: open-water
description: "A survey pattern in open water, no obstacles"
seed: 0
duration_s: 1800
vessel:
  start: {east_m: 0.0, north_m: 0.0, heading_deg: 45.0}
environment:
  current: {east_mps: 0.05, north_mps: 0.0}
  gusts: {std_n: 5.0, time_constant_s: 20.0}
mission:
  cruise_speed_mps: 1.2
  goal_radius_m: 5.0
  waypoints:
    - {east_m: 200.0, north_m: 200.0}
    - {east_m: 400.0, north_m: 200.0}
    - {east_m: 400.0, north_m: 400.0}
    - {east_m: 100.0, north_m: 450.0}
