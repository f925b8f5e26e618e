"""Simulated pressure depth sensor of the AUV (issue 5).

The paper's AUV (Section 2.4, Fig 11) has "a pressure sensor for depth measurements" read by
the Pixhawk (ArduSub) and published over MAVLink (SCALED_PRESSURE2 -> depth). A BlueROV2
carries the Blue Robotics Bar30 (TE MS5837-30BA: 0.2 mbar = 2 mm resolution); ArduSub zeroes
the surface pressure when it arms, so what stays is a small bias (atmospheric drift, water
density) and noise (waves, electronics). Defaults: 10 Hz, 1 cm noise, 2 cm bias (our estimates
of a zeroed Bar30 in a lake; the datasheet's absolute accuracy is much coarser before zeroing).
Depth is clipped at 0 (the sensor cannot read above the surface).

``DepthSensor(DepthParams()).sample(t, truth, rng) -> Depth | None``, truth with ``down`` [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..messages import Depth

__all__ = ["DepthParams", "DepthSensor"]


@dataclass(frozen=True)
class DepthParams:
    rate_hz: float = 10.0
    noise_std_m: float = 0.01
    bias_m: float = 0.02
    frame_id: str = "auv/depth"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ConfigError(f"depth.rate_hz must be > 0, got {self.rate_hz}")
        if not (math.isfinite(self.noise_std_m) and self.noise_std_m >= 0):
            raise ConfigError(f"depth.noise_std_m must be >= 0, got {self.noise_std_m}")
        if not math.isfinite(self.bias_m):
            raise ConfigError(f"depth.bias_m must be finite, got {self.bias_m}")

    @classmethod
    def bar30(cls, **kw) -> "DepthParams":
        """A zeroed Blue Robotics Bar30 on a BlueROV2 (module docstring)."""
        return cls(**kw)


class DepthSensor:
    def __init__(self, params: DepthParams | None = None) -> None:
        self.params = params or DepthParams()
        self.next_time = 0.0

    def sample(self, t: float, truth, rng: np.random.Generator) -> Depth | None:
        p = self.params
        if t + 1e-9 < self.next_time:
            return None
        self.next_time += 1.0 / p.rate_hz
        if self.next_time <= t:
            self.next_time = t + 1.0 / p.rate_hz
        d = truth.down + p.bias_m + p.noise_std_m * rng.standard_normal()
        return Depth(t, p.frame_id, max(float(d), 0.0))
