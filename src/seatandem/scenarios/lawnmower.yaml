# Coverage of an area (the paper's "coverage area ... substituted by a straight-path to
# simplify", Section 3.2.3): a lawnmower pattern over a 40 m x 24 m rectangle.
name: lawnmower
description: "Lawnmower coverage of a 40 m x 24 m area with 8 m lanes; the buoy lies in the third lane"
seed: 0
origin: {lat_deg: 61.49, lon_deg: 23.74}
time: {dt_s: 0.05, max_duration_s: 600, hold_s: 30}
environment:
  current: {speed_mps: 0.05, toward_deg: 180}
  wind: {speed_mps: 3.0, from_deg: 225}
  bottom: {depth_m: 8.0}
targets:
  - {kind: buoy, north_m: 30.0, east_m: 21.0}
auv:
  start: {north_m: 8.0, east_m: 4.0, depth_m: 1.5, yaw_deg: 0.0}
  start_jitter: {position_m: 1.0, yaw_deg: 20.0}
  coverage:
    kind: lawnmower
    area: {north_m: 10.0, east_m: 4.0, length_m: 40.0, width_m: 24.0, heading_deg: 0.0}
    lane_spacing_m: 8.0
  depth_m: 1.5
usv:
  start: {north_m: 0.0, east_m: 0.0, heading_deg: 30.0}
expect: {outcome: target_reached}
