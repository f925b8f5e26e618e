"""Simulated AHRS of the AUV: the Pixhawk's attitude estimate over MAVLink ATTITUDE (issue 5).

Paper Section 2.4: "an AHRS from the flight control for the navigation of the AUV". ArduSub's
EKF on a Pixhawk fuses gyros, accelerometers and a magnetometer; near steel (a harbour, the
USV) the compass heading carries a slowly varying error of a few degrees. Model per output:

- roll, pitch: truth + white noise ``tilt_noise_deg`` (0.2 deg);
- yaw: truth + ``yaw_bias_deg`` + a random-walk bias drift (``yaw_bias_walk_deg_per_sqrt_s``)
  + white noise ``yaw_noise_deg`` (0.5 deg); wrapped with `frames.ssa`;
- rates p, q, r: truth + ``rate_bias_dps`` + white noise ``rate_noise_dps``.

Defaults are our estimates for a calibrated Pixhawk compass in a harbour, not a datasheet.
``Ahrs(AhrsParams()).sample(t, truth, rng) -> Attitude | None`` at ``rate_hz`` (10 Hz, the
usual ArduSub ATTITUDE stream rate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..frames import ssa
from ..messages import Attitude

__all__ = ["AhrsParams", "Ahrs"]


@dataclass(frozen=True)
class AhrsParams:
    rate_hz: float = 10.0
    tilt_noise_deg: float = 0.2
    yaw_noise_deg: float = 0.5
    yaw_bias_deg: float = 1.0
    yaw_bias_walk_deg_per_sqrt_s: float = 0.02
    rate_noise_dps: float = 0.3
    rate_bias_dps: float = 0.05
    frame_id: str = "auv/ahrs"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ConfigError(f"ahrs.rate_hz must be > 0, got {self.rate_hz}")
        for k in ("tilt_noise_deg", "yaw_noise_deg", "yaw_bias_walk_deg_per_sqrt_s", "rate_noise_dps"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"ahrs.{k} must be >= 0, got {v}")
        for k in ("yaw_bias_deg", "rate_bias_dps"):
            if not math.isfinite(getattr(self, k)):
                raise ConfigError(f"ahrs.{k} must be finite, got {getattr(self, k)}")

    @classmethod
    def pixhawk(cls, **kw) -> "AhrsParams":
        return cls(**kw)


class Ahrs:
    def __init__(self, params: AhrsParams | None = None) -> None:
        self.params = params or AhrsParams()
        self.next_time = 0.0
        self.yaw_bias = math.radians(self.params.yaw_bias_deg)
        self._t_last = math.nan

    def sample(self, t: float, truth, rng: np.random.Generator) -> Attitude | None:
        p = self.params
        if t + 1e-9 < self.next_time:
            return None
        self.next_time += 1.0 / p.rate_hz
        if self.next_time <= t:
            self.next_time = t + 1.0 / p.rate_hz
        if not math.isnan(self._t_last):
            self.yaw_bias += math.radians(p.yaw_bias_walk_deg_per_sqrt_s) * math.sqrt(max(t - self._t_last, 0.0)) \
                * rng.standard_normal()
        self._t_last = t
        n = rng.standard_normal(6)
        tilt, yaw_s, rate_s = (math.radians(p.tilt_noise_deg), math.radians(p.yaw_noise_deg),
                               math.radians(p.rate_noise_dps))
        rb = math.radians(p.rate_bias_dps)
        return Attitude(t, p.frame_id,
                        roll=float(truth.roll + tilt * n[0]), pitch=float(truth.pitch + tilt * n[1]),
                        yaw=float(ssa(truth.yaw + self.yaw_bias + yaw_s * n[2])),
                        p=float(getattr(truth, "p", 0.0) + rb + rate_s * n[3]),
                        q=float(getattr(truth, "q", 0.0) + rb + rate_s * n[4]),
                        r=float(truth.r + rb + rate_s * n[5]))
