# Boats and piles between the USV and the target: the LiDAR obstacle avoidance at work
# (paper Section 3.2.2, safety boundary boxes; Fig 17's path with obstacles).
name: harbour-obstacles
description: "Moored boats and piles between the harbour and the buoy: LiDAR obstacle avoidance"
seed: 0
origin: {lat_deg: 61.49, lon_deg: 23.74}
time: {dt_s: 0.05, max_duration_s: 400, hold_s: 30}
environment:
  current: {speed_mps: 0.10, toward_deg: 180}
  wind: {speed_mps: 3.7, from_deg: 202.5}       # the USV test: 3.7 m/s from SSW
  bottom: {depth_m: 8.0}
targets:
  - {kind: buoy, north_m: 38.0, east_m: 19.0}
obstacles:
  # between the USV (west of the target) and the buoy, more than 10 m from the AUV's path so that
  # the sonar does not take them for the target
  - {kind: boat, north_m: 39.0, east_m: -16.0, length_m: 6.0, width_m: 2.5, heading_deg: 10.0}
  - {kind: pile, north_m: 37.5, east_m: -4.0, radius_m: 0.4, height_m: 1.5}
  - {kind: pile, north_m: 44.0, east_m: -8.0, radius_m: 0.4, height_m: 1.5}
auv:
  start: {north_m: 8.0, east_m: 6.0, depth_m: 1.5, yaw_deg: 20.0}
  start_jitter: {position_m: 1.0, yaw_deg: 20.0}
  coverage:
    kind: waypoints
    waypoints: [[12.0, 8.0], [28.0, 16.0], [48.0, 18.0]]
  depth_m: 1.5
usv:
  start: {north_m: 40.0, east_m: -32.0, heading_deg: 90.0}   # west of the target, boats and piles in between
  waypoint_spacing_m: 10.0
  acceptance_radius_m: 5.0
  speed_mps: 2.0
  standoff_m: 5.0
  safety_margin_m: 3.0
link: {delay_s: 0.05, jitter_s: 0.02, loss: 0.0}
expect: {outcome: target_reached}
