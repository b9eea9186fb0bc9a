# The report's scenario 2 (Fig. 8): one waypoint, several scattered boats; the most critical one
# lies on the straight line to the goal.
name: paper-multi-obstacle
description: "Report scenario 2: one waypoint, several scattered obstacles"
seed: 0
duration_s: 1500
vessel:
  start: {east_m: 0.0, north_m: 0.0, heading_deg: 90.0}
environment:
  current: {east_mps: 0.0, north_mps: -0.05}
mission:
  cruise_speed_mps: 1.0
  goal_radius_m: 5.0
  waypoints:
    - {east_m: 1000.0, north_m: 200.0}
obstacles:
  - {east_m: 450.0, north_m: 90.0, heading_deg: 10.0, length_m: 15.0, width_m: 5.0}
  - {east_m: 300.0, north_m: 120.0, heading_deg: 135.0, length_m: 10.0, width_m: 3.5}
  - {east_m: 620.0, north_m: 60.0, heading_deg: 80.0, length_m: 8.0, width_m: 3.0}
  - {east_m: 760.0, north_m: 190.0, heading_deg: 45.0, length_m: 20.0, width_m: 6.0}
  - {east_m: 200.0, north_m: -60.0, heading_deg: 0.0, length_m: 12.0, width_m: 4.0}
