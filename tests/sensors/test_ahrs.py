"""AHRS simulator (issue 5; paper Section 2.4: the flight controller's attitude)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.frames import ssa
from seatandem.messages import Attitude
from seatandem.sensors.ahrs import Ahrs, AhrsParams
from seatandem.sensors.truth import VehicleTruth


def _run(params, yaw=0.3, duration=100.0, dt=0.01, seed=0):
    s = Ahrs(params)
    rng = np.random.default_rng(seed)
    t = VehicleTruth(0.0, 0.0, 0.0, 1.5, roll=0.05, pitch=-0.02, yaw=yaw, r=0.1)
    return [m for k in range(int(round(duration / dt))) if (m := s.sample(k * dt, t, rng)) is not None]


def test_rate_bias_and_noise():
    p = AhrsParams(yaw_bias_deg=2.0, yaw_bias_walk_deg_per_sqrt_s=0.0, yaw_noise_deg=0.5)
    out = _run(p)
    assert len(out) == 1000 and all(isinstance(m, Attitude) for m in out)
    e = np.degrees([ssa(m.yaw - 0.3) for m in out])
    assert np.mean(e) == pytest.approx(2.0, abs=0.05)
    assert np.std(e) == pytest.approx(0.5, rel=0.1)
    assert np.std(np.degrees([m.roll - 0.05 for m in out])) == pytest.approx(0.2, rel=0.1)
    assert np.mean(np.degrees([m.r - 0.1 for m in out])) == pytest.approx(0.05, abs=0.03)


def test_bias_walk_drifts_like_a_random_walk():
    """After 100 s a 0.02 deg/sqrt(s) walk has std 0.2 deg across seeds."""
    p = AhrsParams(yaw_bias_deg=0.0, yaw_noise_deg=0.0, yaw_bias_walk_deg_per_sqrt_s=0.02)
    ends = [math.degrees(ssa(_run(p, seed=s, duration=100.0, dt=0.1)[-1].yaw - 0.3)) for s in range(40)]
    assert np.std(ends) == pytest.approx(0.2, rel=0.35)


def test_yaw_wraps():
    out = _run(AhrsParams(yaw_bias_deg=5.0), yaw=math.radians(178.0), duration=5.0)
    assert all(-math.pi <= m.yaw < math.pi for m in out)


def test_invalid_parameters_name_the_field():
    with pytest.raises(ConfigError, match="yaw_noise_deg"):
        AhrsParams(yaw_noise_deg=-0.1)
    with pytest.raises(ConfigError, match="rate_hz"):
        AhrsParams(rate_hz=0.0)
