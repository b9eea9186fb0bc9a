# Njord's collision-avoidance task 3.1 (team handbook 2024-2025): the vessel at the task's set
# speed, 2 kn, meets Njord's Otter (2 x 1.08 m) entering from starboard at 2.5 kn on a 90 deg
# collision course. Njord's angle is 80-100 deg; a scenario file cannot draw a course, so it
# is fixed at 90. The Otter is timed to meet the vessel where it is at 100 s: it starts from
# rest and runs about 20 m behind a steady 2 kn (open water, seeds 0-1), so x = 84 m. The vessel
# sees with Njord's four cameras: the Otter starts abeam, outside the front camera's 100 deg
# (oracle, seeds 0-9: least clearance 45.0 m with four, 13.4 m with the front one alone).
name: njord-crossing
description: "Njord task 3.1: the Otter crosses from starboard at 2.5 kn, 90 deg, on a collision course"
seed: 0
duration_s: 400
vessel:
  start: {east_m: 0.0, north_m: 0.0, heading_deg: 90.0}
mission:
  cruise_speed_mps: 1.029
  goal_radius_m: 5.0
  waypoints:
    - {east_m: 250.0, north_m: 0.0}
perception:
  cameras: [Front, Starboard, Back, Port]
obstacles:
  - {east_m: 84.0, north_m: -128.6, heading_deg: 0.0, length_m: 2.0, width_m: 1.08,
     velocity: {east_mps: 0.0, north_mps: 1.286}}
