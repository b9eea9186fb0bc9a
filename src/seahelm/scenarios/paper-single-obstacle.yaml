# The report's scenario 1 (Fig. 6-7): one boat on the line from the start to waypoint 1, then
# waypoint 2. At the 1 m/s cruise speed the boat (550 m ahead) comes into the 150 m perception
# range after about 400 s and is met at about 550 s; waypoint 1 is reached at about 1500 s.
name: paper-single-obstacle
description: "Report scenario 1: one obstacle on the way to waypoint 1, then waypoint 2"
seed: 0
duration_s: 2400
vessel:
  start: {east_m: 0.0, north_m: 0.0, heading_deg: 90.0}
environment:
  current: {east_mps: 0.02, north_mps: 0.05}
mission:
  cruise_speed_mps: 1.0
  goal_radius_m: 5.0
  waypoints:
    - {east_m: 1500.0, north_m: 0.0}
    - {east_m: 1500.0, north_m: 400.0}
obstacles:
  # a 12 m boat lying across the track at 30 degrees
  - {east_m: 550.0, north_m: 0.0, heading_deg: 60.0, length_m: 12.0, width_m: 4.0}
