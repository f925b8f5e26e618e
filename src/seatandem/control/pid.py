"""A discrete PID controller for marine autopilots.

u = Kp e + Ki int(e) dt - Kd d(y)/dt (derivative on the measurement, so set-point steps give
no derivative kick), with output limits and conditional-integration anti-windup (the integral
is frozen while the output saturates in the direction of the error; Astrom & Hagglund,
"Advanced PID Control", 2006, Sec 3.5). For headings the error is wrapped with `frames.ssa`
and the measurement derivative uses the wrapped difference, so crossing north is smooth.
An optional first-order low-pass filter on the derivative (time constant `d_filter_s`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError
from ..frames import ssa


@dataclass(frozen=True)
class PidGains:
    """Gains and limits (units: output per unit error, per unit error-second, per unit error/s)."""

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    out_min: float = -math.inf
    out_max: float = math.inf
    i_limit: float = math.inf  # |Ki * integral| never exceeds this (output units)
    d_filter_s: float = 0.0
    angular: bool = False  # wrap the error and the derivative with ssa

    def __post_init__(self) -> None:
        for k in ("kp", "ki", "kd"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"PID gain {k} must be finite and >= 0, got {v}")
        if not self.out_min < self.out_max:
            raise ConfigError(f"PID out_min ({self.out_min}) must be < out_max ({self.out_max})")
        if not (self.i_limit >= 0 and self.d_filter_s >= 0):
            raise ConfigError("PID i_limit and d_filter_s must be >= 0")


class Pid:
    """Stateful PID; `update(setpoint, measurement, dt) -> output` (clamped to the limits)."""

    def __init__(self, gains: PidGains) -> None:
        self.gains = gains
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0
        self._prev_y: float | None = None
        self._d = 0.0

    def _err(self, a: float, b: float) -> float:
        return float(ssa(a - b)) if self.gains.angular else a - b

    def update(self, setpoint: float, measurement: float, dt: float) -> float:
        g = self.gains
        if not (math.isfinite(setpoint) and math.isfinite(measurement)):
            raise ConfigError(f"PID inputs must be finite, got setpoint={setpoint}, measurement={measurement}")
        if not dt > 0:
            raise ConfigError(f"PID dt must be > 0, got {dt}")
        e = self._err(setpoint, measurement)
        if self._prev_y is None:
            dy = 0.0
        else:
            dy = self._err(measurement, self._prev_y) / dt
        self._prev_y = measurement
        if g.d_filter_s > 0:
            a = dt / (g.d_filter_s + dt)
            self._d += a * (dy - self._d)
        else:
            self._d = dy
        p_term = g.kp * e
        d_term = -g.kd * self._d
        i_new = self.integral + e * dt
        if g.ki > 0:
            i_cap = g.i_limit / g.ki
            i_new = min(max(i_new, -i_cap), i_cap)
        u_unsat = p_term + g.ki * i_new + d_term
        u = min(max(u_unsat, g.out_min), g.out_max)
        # conditional integration: keep the new integral unless it pushes further into saturation
        if u == u_unsat or (u_unsat > g.out_max and e < 0) or (u_unsat < g.out_min and e > 0):
            self.integral = i_new
        return u
