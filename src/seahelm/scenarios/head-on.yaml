# A boat comes straight down the vessel's track, 5 m to port of it: it crosses no line of
# sight, so a camera sees it only by its range closing, the hardest motion for a monocular
# camera to measure. The camera perception measures that closing from the growth of the boat's
# box (seahelm.perception.closing_speed) and passes it at 4.1-10.7 m (seeds 0-9; where no
# path clears its predicted motion, the planner plans around where it is now, the safety
# filter guarding that path: docs/perception.md, Known errors); the oracle at 7.8-10.1 m.
name: head-on
description: "A boat coming head on at 1 m/s, 5 m off the track"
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
  - {east_m: 500.0, north_m: 5.0, heading_deg: 270.0, length_m: 12.0, width_m: 4.0,
     velocity: {east_mps: -1.0, north_mps: 0.0}}
