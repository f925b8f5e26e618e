"""Blue Robotics T200 thruster: PWM [us] -> bollard thrust [N], with its dead band.

The curve (our fit to the shape of Blue Robotics' published T200 performance data at 12 V,
"T200 Public Performance Data", bollard pull, Basic ESC):

    d = |pwm - 1500| - dead_band            (dead band about +-36 us: no thrust inside)
    s = d / (400 - dead_band),  0 <= s <= 1
    F = +F_fwd (c s + (1 - c) s^2)           pwm > 1500 + dead_band   (forward, F_fwd ~ 36 N)
    F = -F_rev (c s + (1 - c) s^2)           pwm < 1500 - dead_band   (reverse, F_rev ~ 29 N)

c = 0.58 is the share of the linear term: a quadratic fitted to the published 12 V points has
a slope of about 0.058 N/us just past the dead band forward (0.049 N/us reverse), i.e.
0.57-0.60 of F_max / (400 - dead_band). Values are bollard thrust (no inflow-speed loss), and
the thruster has no dynamics (the ESC and motor settle in well under the 50 ms control step).
PWM outside 1100..1900 is clamped (the ESC's input range). PAPER_NOTES.md "AUV".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError

_JIT = dict(cache=True, fastmath=True, error_model="numpy")


@dataclass(frozen=True)
class T200Params:
    """T200 at 12 V (PAPER_NOTES: 1100-1900 us, 1500 neutral, +-36 us dead band, ~36 N / ~29 N)."""

    pwm_min_us: float = 1100.0
    pwm_max_us: float = 1900.0
    neutral_us: float = 1500.0
    dead_band_us: float = 36.0
    f_fwd_max_n: float = 36.0
    f_rev_max_n: float = 29.0
    linear_frac: float = 0.58

    def __post_init__(self) -> None:
        for k in ("pwm_min_us", "pwm_max_us", "neutral_us", "dead_band_us", "f_fwd_max_n", "f_rev_max_n",
                  "linear_frac"):
            v = getattr(self, k)
            if not math.isfinite(v):
                raise ConfigError(f"t200.{k} must be finite, got {v}")
        if not self.pwm_min_us < self.neutral_us < self.pwm_max_us:
            raise ConfigError(f"t200 needs pwm_min_us < neutral_us < pwm_max_us, got "
                              f"{self.pwm_min_us}, {self.neutral_us}, {self.pwm_max_us}")
        half = min(self.pwm_max_us - self.neutral_us, self.neutral_us - self.pwm_min_us)
        if not 0 <= self.dead_band_us < half:
            raise ConfigError(f"t200.dead_band_us must be in [0, {half}), got {self.dead_band_us}")
        if self.f_fwd_max_n <= 0 or self.f_rev_max_n <= 0:
            raise ConfigError(f"t200 maximum thrusts must be > 0, got {self.f_fwd_max_n}, {self.f_rev_max_n}")
        if not 0 <= self.linear_frac <= 1:
            raise ConfigError(f"t200.linear_frac must be in [0, 1], got {self.linear_frac}")

    @classmethod
    def at_12v(cls) -> "T200Params":
        return cls()

    def as_array(self) -> NDArray[np.float64]:
        """Packed for the kernels: pwm_min, pwm_max, neutral, dead band, F_fwd, F_rev, c."""
        return np.array([self.pwm_min_us, self.pwm_max_us, self.neutral_us, self.dead_band_us,
                         self.f_fwd_max_n, self.f_rev_max_n, self.linear_frac])

    def thrust(self, pwm_us: ArrayLike) -> NDArray[np.float64]:
        """Thrust [N] (positive along the thruster's forward direction) for PWM [us], any shape."""
        x = np.clip(np.asarray(pwm_us, dtype=float), self.pwm_min_us, self.pwm_max_us) - self.neutral_us
        db, c = self.dead_band_us, self.linear_frac
        s_fwd = np.maximum(x - db, 0.0) / (self.pwm_max_us - self.neutral_us - db)
        s_rev = np.maximum(-x - db, 0.0) / (self.neutral_us - self.pwm_min_us - db)
        return (self.f_fwd_max_n * s_fwd * (c + (1.0 - c) * s_fwd)
                - self.f_rev_max_n * s_rev * (c + (1.0 - c) * s_rev))

    def pwm_for_thrust(self, thrust_n: float) -> float:
        """Inverse of `thrust` [us]: the PWM that gives `thrust_n` (clamped to the range; 0 -> neutral)."""
        f = float(thrust_n)
        if not math.isfinite(f):
            raise ConfigError(f"thrust must be finite, got {thrust_n}")
        if f == 0.0:
            return self.neutral_us
        fmax = self.f_fwd_max_n if f > 0 else self.f_rev_max_n
        a = min(abs(f) / fmax, 1.0)
        c = self.linear_frac
        s = a if c == 1.0 else (-c + math.sqrt(c * c + 4.0 * (1.0 - c) * a)) / (2.0 * (1.0 - c))
        span = (self.pwm_max_us - self.neutral_us if f > 0 else self.neutral_us - self.pwm_min_us) - self.dead_band_us
        return self.neutral_us + math.copysign(self.dead_band_us + s * span, f)


@njit(inline="always", **_JIT)
def _thrust(pwm, t):
    """The T200 curve for one PWM [us]; t = T200Params.as_array()."""
    x = min(max(pwm, t[0]), t[1]) - t[2]
    c = t[6]
    if x > t[3]:
        s = (x - t[3]) / (t[1] - t[2] - t[3])
        return t[4] * s * (c + (1.0 - c) * s)
    if x < -t[3]:
        s = (-x - t[3]) / (t[2] - t[0] - t[3])
        return -t[5] * s * (c + (1.0 - c) * s)
    return 0.0
