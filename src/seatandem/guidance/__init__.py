"""guidance: paths, LOS path following and obstacle avoidance (paper Section 3.2).

- `paths`: straight line to a target with 10 m spacing (Section 3.2.3), waypoint lists, lawnmower.
- `los`: `LineOfSight` with the proportional / integral (Eqs 19-22), ILOS and ALOS laws, circle
  (Eq 24) and sphere (Eq 23) of acceptance and the final-waypoint stop.
- `avoidance`: safety boundary boxes around LiDAR obstacles and detours (the paper's ref [10]).
"""
