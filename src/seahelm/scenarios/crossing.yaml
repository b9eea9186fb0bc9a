# A boat crosses the vessel's track at constant velocity, timed to meet it at the crossing
# point: the planner must plan against the boat's predicted motion.
name: crossing
description: "A boat crossing the track at 0.5 m/s on a collision course"
seed: 0
duration_s: 900
vessel:
  start: {east_m: 0.0, north_m: 0.0, heading_deg: 90.0}
mission:
  cruise_speed_mps: 1.0
  goal_radius_m: 5.0
  waypoints:
    - {east_m: 600.0, north_m: 0.0}
obstacles:
  - {east_m: 300.0, north_m: -150.0, heading_deg: 0.0, length_m: 12.0, width_m: 4.0,
     velocity: {east_mps: 0.0, north_mps: 0.5}}
