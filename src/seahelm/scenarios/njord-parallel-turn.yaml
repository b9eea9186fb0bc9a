# Njord's collision-avoidance task 3.2 (team handbook 2024-2025): Njord's Otter (2 x 1.08 m)
# runs parallel to the vessel, 25 m to starboard at the task's set speed, 2 kn, then at a time
# drawn from the run's seed in 80-160 s turns onto a collision course at 2.5 kn: heading
# 53.14 deg, so that its velocity relative to the vessel points straight at it (0.77 m/s
# across, 32 s to meet), whatever the time of the turn. It starts 20 m astern of abeam: the
# vessel starts from rest and runs about 20 m behind a steady 2 kn (open water, seeds 0-1).
# The Otter stays abeam, outside the front camera's 100 deg: the vessel sees with Njord's four
# cameras (with the front one alone, oracle perception, 9 of seeds 0-9 collide; with four, none).
name: njord-parallel-turn
description: "Njord task 3.2: the Otter runs parallel 25 m to starboard, then turns onto a collision course at a random time"
seed: 0
duration_s: 600
vessel:
  start: {east_m: 0.0, north_m: 0.0, heading_deg: 90.0}
mission:
  cruise_speed_mps: 1.029
  goal_radius_m: 5.0
  waypoints:
    - {east_m: 350.0, north_m: 0.0}
perception:
  cameras: [Front, Starboard, Back, Port]
obstacles:
  - {east_m: -20.0, north_m: -25.0, heading_deg: 90.0, length_m: 2.0, width_m: 1.08,
     velocity: {east_mps: 1.029, north_mps: 0.0},
     manoeuvres: [{at_s: [80, 160], heading_deg: 53.14, speed_mps: 1.286}]}
