# a boat 40 m ahead in the camera's view: detections, a map, safety ellipses within seconds
# (tests/logs and tests/test_video.py run it with ground-truth boxes for the detector)
name: boat-ahead
duration_s: 8
vessel:
  start: {east_m: 0.0, north_m: 0.0, heading_deg: 90.0}
mission:
  waypoints:
    - {east_m: 300.0, north_m: 0.0}
perception: {kind: camera, detector: oracle-boxes}
obstacles:
  - {east_m: 40.0, north_m: 5.0, heading_deg: 60.0, length_m: 12.0, width_m: 4.0}
