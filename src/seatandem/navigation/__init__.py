"""navigation: where the vehicles are, from messages only (issue 5).

- `navigation.usbl_nav`: the paper's chain (Section 4.2, Fig 13): a SeaTrac fix in the USV's
  USBL head frame -> rotated by the head's mounting and the USV's GPS-compass heading -> added
  to the USV's GPS position (`geodesy.LocalNed`) -> the AUV in NED, with the AUV's own depth
  (SeaTrac's enhanced mode). `UsblNavigator.on_fix(UsblFix) -> Odometry | None`.
- `navigation.ekf`: beyond the paper, the AUV position filter: USBL positions at their
  measurement time (history re-propagation), depth, AHRS heading and a thruster-driven motion
  model with an estimated current and speed-map scale; a chi-square gate; Odometry with
  covariance at the controller's rate. `AuvPositionFilter`.

Submodules are imported explicitly (the filter pulls in numba).
"""
