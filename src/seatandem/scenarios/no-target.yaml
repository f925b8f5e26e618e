# The AUV searches and finds nothing: at the end of its path it stops and reports no target
# (Section 3.2.3: "if the target detection algorithm does not recognize any target in the
# coverage area, the AUV stops after reaching the last waypoint"). The USV stays in DP.
name: no-target
description: "Nothing to find: the AUV finishes its path, stops and reports no target; the USV stays in DP"
seed: 0
origin: {lat_deg: 61.49, lon_deg: 23.74}
time: {dt_s: 0.05, max_duration_s: 300, hold_s: 5}
environment:
  current: {speed_mps: 0.10, toward_deg: 180}
  wind: {speed_mps: 6.0, from_deg: 225}
  bottom: {depth_m: 8.0}
targets: []
auv:
  start: {north_m: 8.0, east_m: 6.0, depth_m: 1.5, yaw_deg: 20.0}
  start_jitter: {position_m: 1.0, yaw_deg: 20.0}
  coverage:
    kind: waypoints
    waypoints: [[12.0, 8.0], [28.0, 16.0], [48.0, 18.0]]
  depth_m: 1.5
usv:
  start: {north_m: 14.0, east_m: 2.0, heading_deg: 30.0}
expect: {outcome: no_target}
