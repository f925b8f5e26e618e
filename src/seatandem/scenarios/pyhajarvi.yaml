# The field test of Villa et al. 2020, Section 4.3 (Figs 14-19), as one co-operative mission.
# Pyhajarvi lake, Tampere: an estuary with the discharge of a hydro-power plant flowing south.
# The USV waits in DP at the harbour; the AUV follows three waypoints at 1.5 m depth, finds the
# buoy with its sonar, stops and sends /target; the USV drives there and holds its stand-off.
name: pyhajarvi
description: "Field test of Section 4.3: buoy target, three-waypoint AUV path at 1.5 m, southward current, SW wind 6 m/s"
seed: 0
origin: {lat_deg: 61.49, lon_deg: 23.74}
time: {dt_s: 0.05, max_duration_s: 300, hold_s: 30}
environment:
  current: {speed_mps: 0.10, toward_deg: 180}   # the discharge (38 m^3/s) flows TOWARD the south
  wind: {speed_mps: 6.0, from_deg: 225}         # 6 m/s FROM the south-west
  bottom: {depth_m: 8.0}
targets:
  - {kind: buoy, north_m: 38.0, east_m: 19.0}
obstacles: []
auv:
  start: {north_m: 8.0, east_m: 6.0, depth_m: 1.5, yaw_deg: 20.0}
  start_jitter: {position_m: 1.0, yaw_deg: 20.0}   # the paper's random initial pose
  coverage:
    kind: waypoints
    waypoints: [[12.0, 8.0], [28.0, 16.0], [48.0, 18.0]]
  depth_m: 1.5
  lookahead_m: 3.0              # Table 5: LOS Kp = 0.333 = 1 / lookahead
  acceptance_radius_m: 1.371    # R = 3 L_AUV (Eq 23)
  guidance_law: proportional
  surge_pwm_us: 1570
  target_repeat_s: 2.0
usv:
  start: {north_m: 14.0, east_m: 2.0, heading_deg: 30.0}   # waiting off the harbour
  waypoint_spacing_m: 10.0      # Section 3.2.3
  acceptance_radius_m: 5.0      # < spacing (the paper's 2 L = 16 m cannot work with 10 m spacing)
  lookahead_m: 8.0
  speed_mps: 2.0
  standoff_m: 5.0
  safety_margin_m: 3.0
  arrival_tolerance_m: 2.0
link: {delay_s: 0.05, jitter_s: 0.02, loss: 0.0}
expect: {outcome: target_reached}
