# A strong southward current (a high discharge): the proportional LOS of Table 5 drifts
# (PAPER_NOTES: offset Delta tan(beta)); the AUV and USV use the drift-compensating ALOS and ILOS
# laws the paper lists as future work.
name: strong-current
description: "0.2 m/s current toward the south, 6 m/s SW wind: drift-compensating LOS (ALOS for the AUV, ILOS for the USV)"
seed: 0
origin: {lat_deg: 61.49, lon_deg: 23.74}
time: {dt_s: 0.05, max_duration_s: 360, hold_s: 30}
environment:
  current: {speed_mps: 0.20, toward_deg: 180}
  wind: {speed_mps: 6.0, from_deg: 225}
  bottom: {depth_m: 8.0}
targets:
  - {kind: buoy, north_m: 38.0, east_m: 19.0}
auv:
  start: {north_m: 8.0, east_m: 6.0, depth_m: 1.5, yaw_deg: 20.0}
  start_jitter: {position_m: 1.0, yaw_deg: 20.0}
  coverage:
    kind: waypoints
    waypoints: [[12.0, 8.0], [28.0, 16.0], [48.0, 18.0]]
  depth_m: 1.5
  guidance_law: alos
  guidance_gain: 0.02
  surge_pwm_us: 1570
usv:
  start: {north_m: 14.0, east_m: 2.0, heading_deg: 30.0}
  guidance_law: ilos
  guidance_gain: 1.0
  speed_mps: 2.0
expect: {outcome: target_reached}
