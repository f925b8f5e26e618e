"""control: controllers that turn guidance set-points into device commands.

- `pid`: PID with derivative on measurement, limits, anti-windup, angle-aware error.
- `usv_autopilot`: the USV's heading, speed and DP controllers -> JoystickCommand (/Joy_u, /Joy_r)
  through the inverse of the paper's Table 2 (Sections 3.2.2-3.2.3, 4.2).
"""
