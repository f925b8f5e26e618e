"""Depth sensor simulator (issue 5; paper Section 2.4: the AUV's pressure sensor)."""

from __future__ import annotations

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.messages import Depth
from seatandem.sensors.depth import DepthParams, DepthSensor
from seatandem.sensors.truth import VehicleTruth


def _run(params, down=1.5, duration=20.0, dt=0.01, seed=0):
    s = DepthSensor(params)
    rng = np.random.default_rng(seed)
    t = VehicleTruth(0.0, 0.0, 0.0, down)
    return [m for k in range(int(round(duration / dt))) if (m := s.sample(k * dt, t, rng)) is not None]


def test_rate_bias_and_noise():
    out = _run(DepthParams(rate_hz=10.0, noise_std_m=0.01, bias_m=0.02), duration=100.0)
    assert len(out) == 1000 and all(isinstance(m, Depth) for m in out)
    d = np.array([m.depth_m for m in out])
    assert np.mean(d) == pytest.approx(1.52, abs=0.002)
    assert np.std(d) == pytest.approx(0.01, rel=0.1)
    assert out[1].stamp - out[0].stamp == pytest.approx(0.1)


def test_depth_never_reads_above_the_surface():
    out = _run(DepthParams(noise_std_m=0.05, bias_m=0.0), down=0.0)
    assert min(m.depth_m for m in out) == 0.0


def test_invalid_parameters_name_the_field():
    with pytest.raises(ConfigError, match="rate_hz"):
        DepthParams(rate_hz=-1.0)
    with pytest.raises(ConfigError, match="noise_std_m"):
        DepthParams(noise_std_m=float("nan"))
